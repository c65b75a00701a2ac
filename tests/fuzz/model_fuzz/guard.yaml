version: 1
model: x
states: [{id: a, transitions: [{on: go, guard: "count([A]) == 1 && !(b in s)", target: a}]}]
