# a tank and a current past what the simulator can hold (its squares overflow a float)
# expect: 8:37: world.tank.diameter: must be <= 10000 (got 1e+160)
# expect: 10:13: world.current.0: must be <= 10 (got 1e+300)
name: world_out_of_bounds
vehicle: uris
world:
  hold_depth: 0.6
  tank: {shape: cylinder, diameter: 1.0e+160, depth: 1.2}
  vehicle: {position: [-1.2, 0.0, 0.6]}
  current: [1.0e+300, 0.0, 0.0]
  target: {position: [0.4, 0.0, 0.6]}
behaviors:
  target_recovery: {type: recovery, complement_of: target_following}
  target_following:
    type: sonql
    dofs:
      yaw:
        state: [f_y, df_y]
        reward:
          regions: [{variable: f_y, interval: [-0.2, 0.2], reward: 1}]
        sonql: {alpha: 0.1, gamma: 0.9, epsilon: 0.3}
priority: [target_following, target_recovery]
tasks:
  - name: learn_yaw
    learn: [target_following.yaw]
    until: [{duration: 5}]
