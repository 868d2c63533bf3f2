# a task without a timeout never fails, so what it says to do when it fails never applies
# warn: 23:14: tasks.0.retries: task 'learn_yaw' has no timeout (nor a bar it requires), so it never fails: 'retries' never applies
# warn: 24:17: tasks.0.on_failure: task 'learn_yaw' has no timeout (nor a bar it requires), so it never fails: 'on_failure' never applies
name: retry_without_timeout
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
priority: [target_following]
tasks:
  - name: learn_yaw
    retries: 2
    on_failure: continue
    learn: [target_following.yaw]
    until: [{converged: target_following.yaw}]
