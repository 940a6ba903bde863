#pragma once
// How a topic's samples travel, as a plain enum: headers that only name topics need not pull in
// Fast DDS (bus.cpp maps each kind to its QoS).

namespace narrate::dds {

/// How a topic's samples travel (DESIGN §3: state streams vs. plans and formulations).
enum class TopicKind {
  /// best effort, volatile, keep last 64, liveliness watched: the 1 kHz state and command
  /// streams. Reliability's acknowledgements cost as much as the sample itself on every tick, so
  /// the waiting side asks again instead (it sends its request again) in the rare case a
  /// tick's sample does not come.
  Stream,
  /// reliable, transient local, keep last 64, liveliness watched: a tick's data must arrive,
  /// even at a reader its writer matched after writing it
  Lockstep,
  Latched,  ///< reliable, transient local, keep last 1: a late joiner gets the current value
  Events,   ///< reliable, transient local, keep last 64, liveliness watched (progress, verdict)
  Sampled,  ///< best effort, keep last 1 (clock, for observers)
  /// reliable, transient local, keep last 2, liveliness watched, asynchronous publishing: camera
  /// images and clouds (a 640x480 rgb8 image is 900 kB, sent in fragments; the lockstep keeps a
  /// camera at most one frame ahead of its reader, so two samples are all that may wait)
  Frames,
};

/// The QoS of a kind, as plain values (bus.cpp applies it; bags state it as ROS 2 profiles).
struct KindQos {
  bool reliable;
  bool transient_local;
  int depth;                  ///< keep last
  double liveliness_lease_s;  ///< automatic liveliness with this lease; 0: not set
};

/// The QoS of topics of `kind`, with `lease_s` the liveliness lease of the watched kinds.
KindQos qos_of(TopicKind kind, double lease_s);

}  // namespace narrate::dds
