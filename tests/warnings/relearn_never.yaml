# relearn applies when a task that learns runs again (a retry or a restart): not without either, not without learn
# warn: 27:14: tasks.0.relearn: the task never runs again (no 'retries', and no 'on_failure' restarts from it or a task before it): it never applies
# warn: 33:14: tasks.1.relearn: the task learns no DOF ('learn'): nothing to relearn
name: relearn_never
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
    relearn: true
  - name: find
    behaviors: [target_recovery]
    until: [{target_seen: 3}]
    timeout: 30
    retries: 1
    relearn: true
