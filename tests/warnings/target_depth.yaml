# the target 0.28 m above the depth URIS keeps: out of view closer than 0.74 m, where X is rewarded most
# warn: 10:15: world.target.position: the target is 0.28 m above the camera at the depth world.hold_depth keeps: it is out of the camera's view from 0.732 m in, and 'target_following.x' is rewarded most for holding it 0.625-1 m away (f_x in [0.1, 0.4])
name: target_depth
vehicle: uris
world:
  tank: {shape: cylinder, diameter: 4.5, depth: 1.2}
  hold_depth: 0.6
  vehicle: {position: [-1.2, 0.0, 0.6]}
  target:
    position: [0.4, 0.0, 0.32]
behaviors:
  wall_avoidance: {type: repulsion}
  target_following:
    type: sonql
    activation: {when: target_seen}
    dofs:
      x:
        state: [f_x, df_x]
        reward:
          regions: [{variable: f_x, interval: [0.1, 0.4], reward: 1}]
          default: -1
        sonql: {alpha: 0.1, gamma: 0.9, epsilon: 0.3}
  target_recovery: {type: recovery, complement_of: target_following}
priority: [wall_avoidance, target_following, target_recovery]
tasks:
  - name: learn_x
    learn: [target_following.x]
    until: [{converged: target_following.x}]
    timeout: 400
