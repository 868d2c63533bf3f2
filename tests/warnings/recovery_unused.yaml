# recovery settings that another of its settings makes do nothing
# warn: 31:17: behaviors.target_recovery.activation: does nothing: with complement_of, its activation is 1 minus that of 'target_following'
# warn: 33:20: behaviors.target_recovery.back_off_time: does nothing: back_off is 0: it never backs off
# warn: 34:19: behaviors.target_recovery.heave_period: does nothing: heave_amplitude is 0: no vertical sweep
name: recovery_unused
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
          regions: [{variable: f_y, interval: [-0.2, 0.2], reward: 1}]
        sonql: {alpha: 0.1, gamma: 0.9, epsilon: 0.3}
      x:
        state: [f_x, df_x]
        reward:
          regions: [{variable: f_x, interval: [0.1, 0.4], reward: 1}]
        sonql: {alpha: 0.1, gamma: 0.9, epsilon: 0.3}
  target_recovery:
    type: recovery
    complement_of: target_following
    activation: {when: always}
    back_off: 0
    back_off_time: 2.0
    heave_period: 6.0
priority: [wall_avoidance, target_following, target_recovery]
tasks:
  - name: learn_yaw
    learn: [target_following.yaw]
    idle: [target_following.x]       # idle: no warning here
    until: [{converged: target_following.yaw}]
    timeout: 150
