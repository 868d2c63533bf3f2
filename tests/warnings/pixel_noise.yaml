# a camera noise of 0.2 against yaw's best region [-0.2, 0.2]: the 0.8 it converges at is out of reach
# warn: 29:31: tasks.0.until.0.converged.dof: with the profile's sensors.camera.pixel_noise 0.2, f_y held at the middle of [-0.2, 0.2] (reward 1) reads inside it 68% of the steps, else earning 0 at most: 'target_following.yaw' earns 0.68 on average at best, below the threshold 0.8
name: pixel_noise
vehicle: vehicles/noisy_uris.yaml
world:
  tank: {shape: cylinder, diameter: 4.5, depth: 1.2}
  hold_depth: 0.6
  vehicle: {position: [-1.2, 0.0, 0.6]}
  target: {position: [0.4, 0.0, 0.6]}
behaviors:
  wall_avoidance: {type: repulsion}
  target_following:
    type: sonql
    activation: {when: target_seen}
    dofs:
      yaw:
        state: [f_y, df_y]
        reward:
          regions:
            - {variable: f_y, interval: [-0.2, 0.2], reward: 1}
            - {variable: f_y, interval: [-0.4, 0.4], reward: 0}
          default: -1
        sonql: {alpha: 0.1, gamma: 0.9, epsilon: 0.3}
  target_recovery: {type: recovery, complement_of: target_following}
priority: [wall_avoidance, target_following, target_recovery]
tasks:
  - name: learn_yaw
    learn: [target_following.yaw]
    until: [{converged: {dof: target_following.yaw, window: 40}}]
    timeout: 150
