version: 1
model: broken
inputs:
  go: {kind: human_signal}
states:
  - id: a
    entry:
      - invoke: perception.track_hands
        deadline: 10s
        on_timeout: {target: a}
    transitions: [{on: perception.track_hands, target: done}]
  - id: done
    final: true
