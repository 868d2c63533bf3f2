# a 1 m/s current downward: URIS's 20 N of heave thrust cannot hold its drag (less its 2.4 N
# of net buoyancy): the vehicle is carried to the floor, the depth hold on or not
# warn: 11:12: world.current: a vertical current of 1 m/s carries the vehicle to the floor: the heave thrust cancels at most 78% of its drag and the net buoyancy
name: current_vertical
vehicle: uris
world:
  tank: {shape: cylinder, diameter: 4.5, depth: 1.2}
  hold_depth: 0.6
  vehicle: {position: [-1.2, 0.0, 0.6]}
  target: {position: [0.4, 0.0, 0.6]}
  current: [0.0, 0.0, 1.0]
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
