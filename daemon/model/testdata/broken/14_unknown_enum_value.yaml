version: 1
model: broken
inputs:
  go: {kind: human_signal}
domains:
  side: [A, B]
descriptors:
  user_side: {type: enum, of: side, initial: A}
states:
  - id: a
    transitions:
      - {on: go, guard: "user_side == C", target: done}
  - id: done
    final: true
