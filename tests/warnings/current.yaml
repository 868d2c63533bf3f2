# a 1 m/s current: URIS's two surge thrusters (20 N together) cannot cancel its drag (28 N)
# warn: 10:12: world.current: a 1 m/s current drags the vehicle more than its thrusters can cancel, whichever way it faces (at best 71% of the drag)
name: current
vehicle: uris
world:
  tank: {shape: cylinder, diameter: 4.5, depth: 1.2}
  hold_depth: 0.6
  vehicle: {position: [-1.2, 0.0, 0.6]}
  target: {position: [0.4, 0.0, 0.6]}
  current: [0.6, 0.8, 0.0]
behaviors:
  wall_avoidance: {type: repulsion}
  teleoperation: {type: teleoperation}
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
priority:
  - wall_avoidance
  - teleoperation
  - target_following
  - target_recovery
tasks:
  - name: learn_yaw
    learn: [target_following.yaw]
    until: [{converged: target_following.yaw}]
    timeout: 150
