# a task whose conditions need longer than its timeout: it could only fail
# expect: 30:25: tasks.0.until.0.converged: needs 600 steps (180 s at 0.3 s a step), more than the task's timeout of 150 s: it can never hold
# expect: 30:68: tasks.0.until.1: needs a duration of 200 s, more than the task's timeout of 150 s
name: m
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
    until: [{converged: {dof: target_following.yaw, window: 600}}, {duration: 200}]
    timeout: 150
