# a hold depth below the tank floor
# expect: 7:15: world.hold_depth: must keep the hull off the surface and the floor: between 0.175 and 1.025 m (the tank 1.2 m deep, the hull's radius 0.175 m; got 1.5)
name: m
vehicle: uris
world:
  tank: {shape: cylinder, diameter: 4.5, depth: 1.2}
  hold_depth: 1.5
  vehicle: {position: [-1.2, 0.0, 0.6]}
  target: {position: [0.4, 0.0, 0.6]}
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
