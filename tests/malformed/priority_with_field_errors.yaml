# a behavior renamed in one place only, in a file with field errors and an unknown vehicle:
# the priority list is checked all the same, in the one pass
# expect: 10:10: vehicle: unknown vehicle 'odin_xl' (did you mean 'odin'?)
# expect: 12:37: world.tank.diameter: must be > 0 (got -4.5)
# expect: 18:3: behaviors.follow: behavior 'follow' is not in priority: add it
# expect: 25:24: behaviors.follow.dofs.yaw.sonql.alpha: must be > 0 (got -0.1)
# expect: 27:28: priority.1: 'target_following' is not a declared behavior
# expect: 27:46: priority.2: 'wall_avoidance' is listed twice (first at priority.0)
name: m
vehicle: odin_xl
world:
  tank: {shape: cylinder, diameter: -4.5, depth: 1.2}
  hold_depth: 0.6
  vehicle: {position: [-1.2, 0.0, 0.6]}
  target: {position: [0.4, 0.0, 0.6]}
behaviors:
  wall_avoidance: {type: repulsion}
  follow:
    type: sonql
    dofs:
      yaw:
        state: [f_y, df_y]
        reward:
          regions: [{variable: f_y, interval: [-0.2, 0.2], reward: 1}]
        sonql: {alpha: -0.1, gamma: 0.9, epsilon: 0.3}
  target_recovery: {type: recovery, complement_of: target_following}
priority: [wall_avoidance, target_following, wall_avoidance, target_recovery]
tasks:
  - name: learn_yaw
    learn: [follow.yaw]
    until: [{converged: follow.yaw}]
    timeout: 150
