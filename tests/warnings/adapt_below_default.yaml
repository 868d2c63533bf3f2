# the default adapt_below (0.95) above a DOF's best reward (0.5), the DOF adapting in a task
# warn: 20:16: behaviors.target_following.dofs.yaw.sonql.adapt_below: 0.95 (the default) is outside the DOF's rewards (-1 to 0.5): adapting, it sweeps at every step (as null does)
name: adapt_below_default
vehicle: uris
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
          regions: [{variable: f_y, interval: [-0.2, 0.2], reward: 0.5}]
        sonql: {alpha: 0.1, gamma: 0.9, epsilon: 0.3}
  target_recovery: {type: recovery, complement_of: target_following}
priority: [wall_avoidance, target_following, target_recovery]
tasks:
  - name: learn_yaw
    learn: [target_following.yaw]
    until: [{converged: {dof: target_following.yaw, threshold: 0.4}}]
    timeout: 150
  - name: follow
    adapt: [target_following.yaw]
    until: [{duration: 10}]
