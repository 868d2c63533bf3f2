# yaw's actions all turn to starboard: it never holds the target centered (uris_follow with
# yaw's range [0.1, 1]: learn_yaw failed in 8/8 seeds)
# warn: 19:25: behaviors.target_following.dofs.yaw.action.range: [0.1, 1] has no 0: the DOF can never hold still, every action turns the vehicle one way
name: action_without_zero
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
        action: {range: [0.1, 1.0], resolution: 10}
        reward:
          regions: [{variable: f_y, interval: [-0.2, 0.2], reward: 1}]
          default: -1
        sonql: {alpha: 0.1, gamma: 0.9, epsilon: 0.3}
  target_recovery: {type: recovery, complement_of: target_following}
priority: [wall_avoidance, target_following, target_recovery]
tasks:
  - name: learn_yaw
    learn: [target_following.yaw]
    until: [{converged: target_following.yaw}]
    timeout: 150
