# events after a task that ends after 3 steps (0.3 s each): a command acts in a step, and the
# last starts at 0.6 s; a target motion is taken after each step, the last included (0.9 s)
# expect: 35:27: tasks.0.events.0.teleoperate.at: at 0.9 s the task has ended (its last step starts at 0.6 s at the latest): the event never happens
# expect: 36:14: tasks.0.events.1.at: at 1.2 s the task has ended (it ends at 0.9 s at the latest): the event never happens
name: m
vehicle: uris
world:
  tank: {shape: cylinder, diameter: 4.5, depth: 1.2}
  hold_depth: 0.6
  vehicle: {position: [-1.2, 0.0, 0.6]}
  target: {position: [0.4, 0.0, 0.6]}
behaviors:
  wall_avoidance: {type: repulsion}
  operator: {type: teleoperation}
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
priority: [wall_avoidance, operator, target_following, target_recovery]
tasks:
  - name: learn_yaw
    learn: [target_following.yaw]
    until: [{converged: target_following.yaw}, {steps: 3}]
    timeout: 150
    events:
      - teleoperate: {at: 0.9, duration: 1.0, action: {yaw: 0.5}}
      - {at: 1.2, target_motion: {type: static}}
      - {at: 0.9, target_motion: {type: static}}   # taken after the last step: it happens
