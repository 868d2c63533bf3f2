# a target the camera cannot see from the start, beyond its range, that starts moving only in
# a later task: the first task waits for it (a still target in the first task's own event too)
# warn: 10:22: world.target.position: the camera cannot see the still target from the start: 3.02 m from it, beyond its max_range 3 m, until something brings the vehicle within range
name: target_out_of_range_first
vehicle: uris
world:
  tank: {shape: cylinder, diameter: 4.5, depth: 1.2}
  hold_depth: 0.6
  vehicle: {position: [-1.2, 0.0, 0.6]}
  target: {position: [2.0, 0.0, 0.6]}   # 3.2 m from the vehicle (3.02 m from its camera)
behaviors:
  target_following:
    type: sonql
    dofs:
      yaw:
        state: [f_y, df_y]
        reward:
          regions: [{variable: f_y, interval: [-0.2, 0.2], reward: 1}]
        sonql: {alpha: 0.1, gamma: 0.9, epsilon: 0.3}
priority: [target_following]
tasks:
  - name: learn_yaw
    timeout: 60
    learn: [target_following.yaw]
    events:
      - {at: 0.0, target_motion: {type: static}}
    until: [{converged: target_following.yaw}]
  - name: follow
    events:
      - {at: 0.0, target_motion: {type: circle, center: [0.0, 0.0], radius: 0.8, speed: 0.05}}
    until: [{duration: 30}]
