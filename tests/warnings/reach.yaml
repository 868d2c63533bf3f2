# a repulsion that reaches the whole tank, and a target sent farther than the tank allows
# warn: 12:79: behaviors.wall_avoidance.influence_distance: 2.3 m reaches every point of the tank
# warn: 29:65: tasks.0.events.0.target_motion.retreat: the target can never be 5 m from the vehicle
name: reach
vehicle: uris
world:
  tank: {shape: cylinder, diameter: 4.5, depth: 1.2}
  hold_depth: 0.6
  vehicle: {position: [-1.2, 0.0, 0.6]}
  target: {position: [0.4, 0.0, 0.6]}
behaviors:
  wall_avoidance: {type: repulsion, safety_distance: 0.2, influence_distance: 2.3}
  target_following:
    type: sonql
    activation: {when: target_seen}
    dofs:
      yaw:
        state: [f_y, df_y]
        reward:
          regions: [{variable: f_y, interval: [-0.2, 0.2], reward: 1}]
        sonql: {alpha: 0.1, gamma: 0.9, epsilon: 0.3}
  target_recovery: {type: recovery, complement_of: target_following}
priority: [wall_avoidance, target_following, target_recovery]
tasks:
  - name: learn_yaw
    learn: [target_following.yaw]
    events:
      - at: 0.0
        target_motion: {type: approach, distance: 0.5, retreat: 5.0, speed: 0.1}
    until: [{converged: target_following.yaw}]
    timeout: 150
