//! MCAP recording of trials (DESIGN §9, last bullet): one file per trial that Foxglove and the
//! official `mcap` readers open, and a bounded reader for MCAP files a user hands us.
//!
//! - [`write_trial_mcap`] turns a trial's history and scene track
//!   ([`crate::runtime::SceneTrack`]) into MCAP ([`mod@write`]) with the
//!   Foxglove JSON schemas of [`foxglove`]. Log time is simulated time: the same trial gives
//!   the same bytes.
//! - [`read_mcap_info`] / [`inspect_mcap`] ([`read`]): channels, schemas, message counts and
//!   time range of any MCAP file, with every record length bounded by the file's size.
//!
//! Ghost colours follow the paper (§III): the **yellow** ghost is the IK solution the robot
//! follows (kinematics streaming, and feedback while executing); the **gray** ghost previews
//! the motion the assistance proposes, with the **splines** of its palm path and the
//! reference.

pub mod foxglove;
pub mod read;
pub mod write;

pub use read::{ChannelInfo, McapInfo, McapReadError, SchemaInfo, inspect_mcap, read_mcap_info};
pub use write::{
    RecordError, RecordSummary, SceneModel, TopicSummary, trial_file_name, trial_mcap_bytes,
    write_trial_mcap,
};
