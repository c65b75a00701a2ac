/* api/abi_golden_offsets.h — the byte layout of every struct of the plugin ABI 1.x, as
 * plugin binaries built against ABI 1.0 see it (LP64: x86_64, aarch64), written down once.
 *
 * Included by the header tests compiled as C11, C++17 and C++20
 * (daemon/host/abi_headers_c11_test.c, abi_headers_cxx_test.cc). A field inserted in the
 * middle of a struct, a field removed, a type widened or reordered moves an offset and
 * fails the build of all three, naming the field. The ABI may only grow at the end of a
 * struct (its `size` field tells the reader how much is there: docs/plugins.md). When a
 * minor revision appends a field, append its golden line here; never edit a line.
 * Not installed: it is the ABI's own test, not part of the SDK. */
#ifndef HRC_ABI_GOLDEN_OFFSETS_H_
#define HRC_ABI_GOLDEN_OFFSETS_H_

#include <stddef.h>

#include "hrc/plugin.h"

#ifdef __cplusplus
#define HRC_GOLDEN_ASSERT static_assert
#else
#define HRC_GOLDEN_ASSERT _Static_assert
#endif

/* HRC_GOLDEN(struct, field, offset): the field sits at exactly this byte offset. */
#define HRC_GOLDEN(S, F, OFF) \
  HRC_GOLDEN_ASSERT(offsetof(S, F) == (OFF), #S "." #F " moved: the ABI only grows at the end")
#define HRC_GOLDEN_SIZE(S, N) \
  HRC_GOLDEN_ASSERT(sizeof(S) == (N), "sizeof(" #S ") changed: append fields, never insert")

#if defined(__LP64__) || defined(_LP64)
HRC_GOLDEN_ASSERT(sizeof(void*) == 8 && sizeof(size_t) == 8, "LP64 layout below");

HRC_GOLDEN(hrc_request_id, seq, 0);
HRC_GOLDEN(hrc_request_id, index, 8);
HRC_GOLDEN(hrc_request_id, reserved, 12);
HRC_GOLDEN_SIZE(hrc_request_id, 16);

HRC_GOLDEN(hrc_frame, size, 0);
HRC_GOLDEN(hrc_frame, frame_id, 8);
HRC_GOLDEN(hrc_frame, vtime, 16);
HRC_GOLDEN(hrc_frame, width, 24);
HRC_GOLDEN(hrc_frame, height, 28);
HRC_GOLDEN(hrc_frame, rgb, 32);
HRC_GOLDEN(hrc_frame, depth, 40);

HRC_GOLDEN(hrc_host, size, 0);
HRC_GOLDEN(hrc_host, ctx, 8);
HRC_GOLDEN(hrc_host, propose, 16);
HRC_GOLDEN(hrc_host, complete, 24);
HRC_GOLDEN(hrc_host, log, 32);
HRC_GOLDEN(hrc_host, config, 40);
HRC_GOLDEN(hrc_host, now_vtime, 48);
HRC_GOLDEN(hrc_host, is_cancelled, 56);
HRC_GOLDEN(hrc_host, frame_get, 64);
HRC_GOLDEN(hrc_host, frame_release, 72);

HRC_GOLDEN(hrc_world, size, 0);
HRC_GOLDEN(hrc_world, deliver, 8);
HRC_GOLDEN(hrc_world, next_time, 16);
HRC_GOLDEN(hrc_world, advance, 24);
HRC_GOLDEN(hrc_world, resume, 32);

HRC_GOLDEN(hrc_plugin, size, 0);
HRC_GOLDEN(hrc_plugin, plugin_data, 8);
HRC_GOLDEN(hrc_plugin, start_action, 16);
HRC_GOLDEN(hrc_plugin, cancel, 24);
HRC_GOLDEN(hrc_plugin, destroy, 32);
HRC_GOLDEN(hrc_plugin, world, 40);

HRC_GOLDEN(hrc_plugin_descriptor, size, 0);
HRC_GOLDEN(hrc_plugin_descriptor, abi_major, 8);
HRC_GOLDEN(hrc_plugin_descriptor, abi_minor, 12);
HRC_GOLDEN(hrc_plugin_descriptor, id, 16);
HRC_GOLDEN(hrc_plugin_descriptor, version, 24);
HRC_GOLDEN(hrc_plugin_descriptor, kind, 32);
HRC_GOLDEN(hrc_plugin_descriptor, event_types, 40);
HRC_GOLDEN(hrc_plugin_descriptor, actions, 48);
HRC_GOLDEN(hrc_plugin_descriptor, description, 56);
HRC_GOLDEN(hrc_plugin_descriptor, create, 64);

/* The 1.0 structs end here; these sizes are what a 1.0 plugin puts in `size`. */
#define HRC_GOLDEN_V1_0_FRAME_SIZE 48
#define HRC_GOLDEN_V1_0_HOST_SIZE 80
#define HRC_GOLDEN_V1_0_WORLD_SIZE 40
#define HRC_GOLDEN_V1_0_PLUGIN_SIZE 48
#define HRC_GOLDEN_V1_0_DESCRIPTOR_SIZE 72
HRC_GOLDEN_ASSERT(sizeof(hrc_frame) >= HRC_GOLDEN_V1_0_FRAME_SIZE, "hrc_frame shrank");
HRC_GOLDEN_ASSERT(sizeof(hrc_host) >= HRC_GOLDEN_V1_0_HOST_SIZE, "hrc_host shrank");
HRC_GOLDEN_ASSERT(sizeof(hrc_world) >= HRC_GOLDEN_V1_0_WORLD_SIZE, "hrc_world shrank");
HRC_GOLDEN_ASSERT(sizeof(hrc_plugin) >= HRC_GOLDEN_V1_0_PLUGIN_SIZE, "hrc_plugin shrank");
HRC_GOLDEN_ASSERT(sizeof(hrc_plugin_descriptor) >= HRC_GOLDEN_V1_0_DESCRIPTOR_SIZE,
                  "hrc_plugin_descriptor shrank");

/* ABI 1.1: appended fields and the extension structs. */
HRC_GOLDEN(hrc_host, get_extension, 80);
HRC_GOLDEN_SIZE(hrc_host, 88);
HRC_GOLDEN(hrc_plugin, get_extension, 48);
HRC_GOLDEN_SIZE(hrc_plugin, 56);
HRC_GOLDEN(hrc_plugin_descriptor, init, 72);
HRC_GOLDEN(hrc_plugin_descriptor, deinit, 80);
HRC_GOLDEN(hrc_plugin_descriptor, max_instances, 88);
HRC_GOLDEN(hrc_plugin_descriptor, reserved, 92);
HRC_GOLDEN_SIZE(hrc_plugin_descriptor, 96);
HRC_GOLDEN(hrc_host_info, size, 0);
HRC_GOLDEN(hrc_host_info, instance_id, 8);
HRC_GOLDEN(hrc_host_info, library_id, 16);
HRC_GOLDEN(hrc_host_info, plugin_path, 24);
HRC_GOLDEN(hrc_host_info, host_abi_major, 32);
HRC_GOLDEN(hrc_host_info, host_abi_minor, 36);
HRC_GOLDEN(hrc_host_streaming, size, 0);
HRC_GOLDEN(hrc_host_streaming, wait, 8);
HRC_GOLDEN(hrc_plugin_clock, size, 0);
HRC_GOLDEN(hrc_plugin_clock, advanced, 8);
/* ABI 1.1: hrc.frames/1 (hrc_frame's appended fields, the camera, buffer and extension
 * structs). */
HRC_GOLDEN(hrc_frame, camera_id, 48);
HRC_GOLDEN(hrc_frame, rgb_stride, 56);
HRC_GOLDEN(hrc_frame, depth_stride, 60);
HRC_GOLDEN(hrc_frame, fx, 64);
HRC_GOLDEN(hrc_frame, fy, 72);
HRC_GOLDEN(hrc_frame, cx, 80);
HRC_GOLDEN(hrc_frame, cy, 88);
HRC_GOLDEN(hrc_frame, distortion, 96);
HRC_GOLDEN(hrc_frame, pose, 136);
HRC_GOLDEN(hrc_frame, content_hash, 264);
HRC_GOLDEN(hrc_frame, camera_frame, 272);
HRC_GOLDEN_SIZE(hrc_frame, 280);
HRC_GOLDEN(hrc_camera_desc, size, 0);
HRC_GOLDEN(hrc_camera_desc, camera_id, 8);
HRC_GOLDEN(hrc_camera_desc, width, 16);
HRC_GOLDEN(hrc_camera_desc, height, 20);
HRC_GOLDEN(hrc_camera_desc, streams, 24);
HRC_GOLDEN(hrc_camera_desc, reserved, 28);
HRC_GOLDEN(hrc_camera_desc, rate_hz, 32);
HRC_GOLDEN(hrc_camera_desc, fx, 40);
HRC_GOLDEN(hrc_camera_desc, fy, 48);
HRC_GOLDEN(hrc_camera_desc, cx, 56);
HRC_GOLDEN(hrc_camera_desc, cy, 64);
HRC_GOLDEN(hrc_camera_desc, distortion, 72);
HRC_GOLDEN(hrc_camera_desc, producer_id, 112);
HRC_GOLDEN(hrc_camera_desc, ring_slots, 120);
HRC_GOLDEN(hrc_camera_desc, reserved2, 124);
HRC_GOLDEN_SIZE(hrc_camera_desc, 128);
HRC_GOLDEN(hrc_frame_buffer, size, 0);
HRC_GOLDEN(hrc_frame_buffer, slot, 8);
HRC_GOLDEN(hrc_frame_buffer, width, 16);
HRC_GOLDEN(hrc_frame_buffer, height, 20);
HRC_GOLDEN(hrc_frame_buffer, rgb, 24);
HRC_GOLDEN(hrc_frame_buffer, depth, 32);
HRC_GOLDEN(hrc_frame_buffer, rgb_stride, 40);
HRC_GOLDEN(hrc_frame_buffer, depth_stride, 44);
HRC_GOLDEN_SIZE(hrc_frame_buffer, 48);
HRC_GOLDEN(hrc_host_frames, size, 0);
HRC_GOLDEN(hrc_host_frames, add_camera, 8);
HRC_GOLDEN(hrc_host_frames, subscribers, 16);
HRC_GOLDEN(hrc_host_frames, acquire, 24);
HRC_GOLDEN(hrc_host_frames, publish, 32);
HRC_GOLDEN(hrc_host_frames, abandon, 40);
HRC_GOLDEN(hrc_host_frames, subscribe, 48);
HRC_GOLDEN(hrc_host_frames, unsubscribe, 56);
HRC_GOLDEN(hrc_host_frames, next, 64);
HRC_GOLDEN(hrc_host_frames, frame_get, 72);
HRC_GOLDEN(hrc_host_frames, frame_release, 80);
HRC_GOLDEN(hrc_host_frames, camera, 88);
HRC_GOLDEN(hrc_host_frames, camera_at, 96);
HRC_GOLDEN_SIZE(hrc_host_frames, 104);
HRC_GOLDEN(hrc_plugin_frames_sink, size, 0);
HRC_GOLDEN(hrc_plugin_frames_sink, frames_ready, 8);
HRC_GOLDEN_SIZE(hrc_plugin_frames_sink, 16);
HRC_GOLDEN(hrc_plugin_replay, size, 0);
HRC_GOLDEN(hrc_plugin_replay, actions, 8);
HRC_GOLDEN_SIZE(hrc_plugin_replay, 16);
HRC_GOLDEN(hrc_host_cell, size, 0);
HRC_GOLDEN(hrc_host_cell, description, 8);
HRC_GOLDEN(hrc_host_cell, sha256, 16);
HRC_GOLDEN_SIZE(hrc_host_cell, 24);
#endif /* LP64 */

#endif /* HRC_ABI_GOLDEN_OFFSETS_H_ */
