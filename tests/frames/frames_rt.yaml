# tests/frames/frames_rt.yaml — the --realtime model of the frames scenario
# (tests/frames_e2e_test.cc): a consumer that subscribes to camera `head` and takes no frame
# for 500 ms of virtual time, so the host drops its oldest untaken frames (counted in
# daemon.status, recorded as frames_dropped), then finishes.
version: 1
model: frames_rt
inputs:
  tick: {kind: observation}
actions:
  perception.ignore_frames:
    class: recognition
    deadline: 2s
initial: ignoring
states:
  - id: ignoring
    entry:
      - invoke: perception.ignore_frames
        as: ignored
        args: {camera: head, until_ns: 500000000}
        deadline: 2s
        on_failure: {target: failed}
        on_timeout: {target: timed_out}
    transitions:
      - {on: ignored, target: done}
  - {id: done, final: true}
  - {id: failed, final: true}
  - {id: timed_out, final: true}
