# the target circles at 0.5 m/s, URIS surges at 0.3 m/s at most: it falls behind (coming at
# the vehicle as fast, without retreating, as uris_wall's target does, it is not followed)
# warn: 30:79: tasks.0.events.0.target_motion.speed: the target moves at 0.5 m/s, faster than the vehicle can (its max_velocity: x 0.3 m/s)
name: target_speed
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
          default: -1
        sonql: {alpha: 0.1, gamma: 0.9, epsilon: 0.3}
  target_recovery: {type: recovery, complement_of: target_following}
priority: [wall_avoidance, target_following, target_recovery]
tasks:
  - name: learn_yaw
    learn: [target_following.yaw]
    events:
      - at: 0.0
        target_motion: {type: circle, center: [0.0, 0.0], radius: 0.8, speed: 0.5}
    until: [{converged: target_following.yaw}]
    timeout: 150
  - name: pull_back
    events:
      - {at: 0.0, target_motion: {type: approach, distance: 0.5, speed: 0.5}}
    until: [{duration: 30}]
