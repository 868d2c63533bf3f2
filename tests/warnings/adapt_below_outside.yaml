# a DOF's adapt_below beyond its best reward: adapting, it sweeps at every step
# warn: 20:68: behaviors.target_following.dofs.yaw.sonql.adapt_below: 1.5 is outside the DOF's rewards (-1 to 1): adapting, it sweeps at every step (as null does)
name: adapt_below_outside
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
        sonql: {alpha: 0.1, gamma: 0.9, epsilon: 0.3, adapt_below: 1.5}
  target_recovery: {type: recovery, complement_of: target_following}
priority: [wall_avoidance, target_following, target_recovery]
tasks:
  - name: learn_yaw
    learn: [target_following.yaw]
    until: [{converged: target_following.yaw}]
    timeout: 150
  - name: follow
    adapt: [target_following.yaw]
    until: [{duration: 10}]
