# heave commanded while world.hold_depth holds the depth; an expect with no bar in a task a sweep does not focus on
# warn: 24:87: behaviors.target_recovery.heave_amplitude: world.hold_depth keeps the vehicle at 0.6 m whatever z says: its vertical sweep does nothing
# warn: 31:13: tasks.0.expect: it expects nothing: give it 'mean_reward' or 'min_wall_distance'
# warn: 34:69: tasks.1.events.0.teleoperate.action.z: world.hold_depth keeps the vehicle at 0.6 m whatever z says: the command's z does nothing
name: heave_held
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
  teleoperation: {type: teleoperation}
  target_recovery: {type: recovery, complement_of: target_following, heave_amplitude: 0.3}
priority: [wall_avoidance, teleoperation, target_following, target_recovery]
tasks:
  - name: learn_yaw
    learn: [target_following.yaw]
    until: [{converged: target_following.yaw}]
    timeout: 150
    expect: {}
  - name: push
    events:
      - teleoperate: {at: 0.0, duration: 4.0, action: {yaw: 0.8, z: 0.5}}
    until: [{duration: 4.0}]
    expect: {min_wall_distance: 0.05}
