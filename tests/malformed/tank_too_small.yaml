# a tank narrower than the vehicle's hull (0.35 m): one problem, at the tank
# expect: 6:9: world.tank: the tank (0.3 m across, 1.2 m deep) has no room for the vehicle's hull (0.35 m across)
name: m
vehicle: uris
world:
  tank: {shape: cylinder, diameter: 0.3, depth: 1.2}
  hold_depth: 0.6
  vehicle: {position: [0.0, 0.0, 0.6]}
  target: {position: [0.0, 0.0, 0.6]}
behaviors:
  wall_avoidance: {type: repulsion}
  target_following:
    type: sonql
    dofs:
      yaw:
        state: [f_y, df_y]
        reward:
          regions:
            - {variable: f_y, interval: [-0.2, 0.2], reward: 1}
        sonql:
          alpha: 0.1
          gamma: 0.9
          epsilon: 0.3
  target_recovery: {type: recovery, complement_of: target_following}
priority: [wall_avoidance, target_following, target_recovery]
tasks:
  - name: learn_yaw
    learn: [target_following.yaw]
    until: [{converged: target_following.yaw}]
    timeout: 150
