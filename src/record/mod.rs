//! MCAP recording of trials (DESIGN §9, last bullet): one file per trial that Foxglove and the
//! official `mcap` readers open, and a bounded reader for MCAP files a user hands us.
//!
//! - [`SceneStream`] ([`stream`]) turns a trial's history and scene track
//!   ([`crate::runtime::SceneTrack`]) into messages, sample by sample, on a context of
//!   Foxglove's official SDK (the `foxglove` crate): its typed protobuf schemas for Foxglove's
//!   types, JSON for our own two topics ([`foxglove`]). Log time is simulated time: the same
//!   trial gives the same bytes.
//! - [`write_trial_mcap`] ([`mod@write`]): the stream into the SDK's MCAP writer, after the
//!   trial.
//! - [`LiveView`] ([`live`]): the stream into the SDK's WebSocket server while the trial runs
//!   (`teleassist trial --live`).
//! - [`read_mcap_info`] / [`inspect_mcap`] ([`read`]): channels, schemas, message counts and
//!   time range of any MCAP file, with every record length bounded by the file's size.
//!
//! Ghost colours follow the paper (§III): the **yellow** ghost is the IK solution the robot
//! follows (kinematics streaming, and feedback while executing); the **gray** ghost previews
//! the motion the assistance proposes, with the **splines** of its palm path and the
//! reference.

pub mod foxglove;
pub mod live;
pub mod read;
pub mod scene;
pub mod stream;
pub mod write;

pub use live::{DEFAULT_LIVE_ADDR, LiveOptions, LivePace, LiveView};

pub use read::{ChannelInfo, McapInfo, McapReadError, SchemaInfo, inspect_mcap, read_mcap_info};
pub use scene::{RecordError, SceneModel, TopicSummary};
pub use stream::{PREVIEW_LOOP_S, SceneStream, TOPICS};
pub use write::{RecordSummary, trial_file_name, trial_mcap_bytes, write_trial_mcap};
