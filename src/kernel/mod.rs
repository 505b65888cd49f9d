//! The simulation kernel: time, the event queue, RNG streams and the trace
//! digest. It knows nothing of acoustics, vehicles or protocols.

mod digest;
mod hash;
mod heap;
mod queue;
mod radix;
mod rng;
mod time;

pub use digest::TraceDigest;
pub use hash::{FastBuild, FastHasher};
pub use queue::{EventQueue, Popped, TimerKey};
pub use rng::{stream_id, stream_rng, Purpose, StreamRng};
pub use time::{SimDuration, SimTime};

/// Dense identifier of a network node or vehicle (0-based, in scenario
/// order). Dense ids index `Vec`s, so nothing depends on hash order.
pub type NodeId = u32;
