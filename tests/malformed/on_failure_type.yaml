# on_failure is a word or a mapping
# expect: 28:17: tasks.0.on_failure: must be 'stop', 'continue' or {restart_from: TASK} (got a list)
# expect: 32:17: tasks.1.on_failure: must be 'stop', 'continue' or {restart_from: TASK} (got the string 'restart')
# expect: 35:17: tasks.2.on_failure: must be 'stop', 'continue' or {restart_from: TASK} (got the string 'stpo') (did you mean 'stop'?)
name: on_failure_type
vehicle: uris
world:
  tank: {shape: cylinder, diameter: 4.5, depth: 1.2}
  hold_depth: 0.6
  vehicle: {position: [-1.2, 0.0, 0.6]}
  target: {position: [0.4, 0.0, 0.6]}
behaviors:
  target_following:
    type: sonql
    dofs:
      yaw:
        state: [f_y, df_y]
        reward:
          regions: [{variable: f_y, interval: [-0.2, 0.2], reward: 1}]
        sonql: {alpha: 0.1, gamma: 0.9, epsilon: 0.3}
  target_recovery: {type: recovery, complement_of: target_following}
priority: [target_following, target_recovery]
tasks:
  - name: learn_yaw
    learn: [target_following.yaw]
    until: [{converged: target_following.yaw}]
    timeout: 60
    on_failure: [restart_from, find]
  - name: find
    until: [{target_seen: 3}]
    timeout: 30
    on_failure: restart
  - name: hold
    until: [{duration: 5}]
    on_failure: stpo
