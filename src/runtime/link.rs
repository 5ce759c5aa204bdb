//! The link between the operator's station and the robot (DESIGN §7, latency): what the
//! operator sees of the remote scene arrives late, and its commands arrive late and, for the
//! hand targets, at the kinematics stream's rate.
//!
//! - **The remote view.** At every control tick the trial captures what the station shows of
//!   the robot and the door ([`RemoteView`]: the head camera's eye, the palms, the chest, the
//!   hand's grip, the lever and the leaf, the head camera's estimate of the door, the ghost
//!   robot); the station shows the newest view captured at or before `t − τ_v`. Before the
//!   first `τ_v` it shows the first view: the robot stood still before the trial began. The
//!   assistance runs on the station (IHMC's ProMP assistant is part of the VR user interface),
//!   so it sees the same delayed view as the operator; the panel and the preview are drawn
//!   there and are not delayed.
//! - **The commands.** The hand targets (the operator's hand in direct control, the
//!   assistance's palm command in DC-AA, a scripted stream's targets) are sent at the first
//!   control tick at or after each multiple of the stream's period, and reach the controller
//!   `τ_c` later, where each is held until the next arrives (a zero-order hold). A gripper
//!   command is an event, sent when it is made, and arrives `τ_c` later.
//!
//! Latencies are counted in base ticks (`τ / dt`, rounded) and take effect at control ticks,
//! so a latency between two control ticks acts as the next longer one. With no latency and
//! no stream rate the link is the identity: the trial is the same bits as without one.

use std::collections::VecDeque;

use nalgebra::{DVector, Vector3};

use crate::assist::GripperAction;
use crate::control::IkTargets;
use crate::pose::Pose;
use crate::scenario::LinkSpec;

/// What the operator's station shows of the robot and the door at one control tick.
#[derive(Debug, Clone, PartialEq)]
pub struct RemoteView {
    pub eye: Vector3<f64>,
    /// Left and right palm.
    pub palms: [Pose; 2],
    pub chest: Pose,
    /// Whether the operated hand is closed.
    pub gripper_closed: bool,
    pub lever_angle_rad: f64,
    pub leaf_angle_rad: f64,
    /// The head camera's estimate of `T_world_door` (`None`: not seen).
    pub object: Option<Pose>,
    /// The ghost robot's configuration.
    pub ghost_q: DVector<f64>,
}

impl RemoteView {
    /// A view with everything at the world's origin and the ghost at `ghost_q`: the shape of
    /// a trial's views before the first is captured into it.
    pub fn blank(ghost_q: DVector<f64>) -> RemoteView {
        RemoteView {
            eye: Vector3::zeros(),
            palms: [Pose::identity(); 2],
            chest: Pose::identity(),
            gripper_closed: false,
            lever_angle_rad: 0.0,
            leaf_angle_rad: 0.0,
            object: None,
            ghost_q,
        }
    }
}

/// A command on its way to the robot.
// Queued by value in a buffer sized once: boxing the larger variant would allocate per tick.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Message {
    Targets(IkTargets),
    Gripper(GripperAction),
}

/// One trial's link (module documentation). Its buffers are sized when it is built, so
/// sending, receiving and capturing allocate nothing.
#[derive(Debug, Clone)]
pub struct Link {
    video_lag_ticks: u64,
    command_lag_ticks: u64,
    /// Base ticks per stream period (`None`: every control tick sends).
    stream_period_ticks: Option<f64>,
    /// The stream period of the last send.
    last_period: Option<u64>,
    /// Views by the base tick they were captured at, oldest first; `views[0]` is the one
    /// shown.
    views: VecDeque<(u64, RemoteView)>,
    /// Views no longer needed, kept for their buffers.
    spare: Vec<RemoteView>,
    /// Messages by the base tick they arrive at, in the order sent.
    in_flight: VecDeque<(u64, Message)>,
}

impl Link {
    /// The link `spec` says, for a trial of base step `dt` whose control ticks come every
    /// `control_every` base ticks, showing `first` until later views are due.
    pub fn new(spec: &LinkSpec, dt: f64, control_every: u64, first: RemoteView) -> Link {
        let ticks = |s: f64| (s / dt).round().max(0.0) as u64;
        let video_lag_ticks = ticks(spec.video_latency_s);
        let command_lag_ticks = ticks(spec.command_latency_s);
        let control_every = control_every.max(1);
        // The views from the one shown to the newest, and the newest before the shown one
        // is dropped.
        let views_needed = (video_lag_ticks.div_ceil(control_every) + 2) as usize;
        // At most a target and a gripper command per control tick are on their way.
        let messages_needed = 2 * (command_lag_ticks.div_ceil(control_every) + 2) as usize;
        let mut spare = vec![first.clone(); views_needed];
        let mut views = VecDeque::with_capacity(views_needed);
        views.push_back((0, spare.pop().unwrap_or(first)));
        Link {
            video_lag_ticks,
            command_lag_ticks,
            stream_period_ticks: spec.command_rate_hz.map(|hz| 1.0 / (hz * dt)),
            last_period: None,
            views,
            spare,
            in_flight: VecDeque::with_capacity(messages_needed),
        }
    }

    /// Captures the view of control tick `tick`, written by `fill` into a buffer of the same
    /// shape as the first view, and returns the view the station shows at `tick`.
    pub fn capture(&mut self, tick: u64, fill: impl FnOnce(&mut RemoteView)) -> &RemoteView {
        let mut view = match self.spare.pop() {
            Some(view) => view,
            // Never: the link is built with a buffer for every view it keeps.
            None => self.views[0].1.clone(),
        };
        fill(&mut view);
        if self.views.front().is_some_and(|(at, _)| *at == tick) {
            // The first control tick replaces the view the link was built with.
            if let Some((_, old)) = self.views.pop_front() {
                self.spare.push(old);
            }
        }
        self.views.push_back((tick, view));
        let shown_at = tick.saturating_sub(self.video_lag_ticks);
        while self.views.get(1).is_some_and(|(at, _)| *at <= shown_at) {
            if let Some((_, old)) = self.views.pop_front() {
                self.spare.push(old);
            }
        }
        &self.views[0].1
    }

    /// The view shown at the last capture (before the first: the one the link was built with).
    pub fn shown(&self) -> &RemoteView {
        &self.views[0].1
    }

    /// Hands the station's commands of control tick `tick` to the link: the targets if the
    /// stream sends at this tick, the gripper command if there is one.
    pub fn send(&mut self, tick: u64, targets: IkTargets, gripper: Option<GripperAction>) {
        let sends = match self.stream_period_ticks {
            None => true,
            Some(period) => {
                // The first tick at or after each period's start (1e-9: a period of whole
                // ticks must not slip a tick to rounding).
                let index = (tick as f64 / period + 1e-9).floor() as u64;
                let new = self.last_period != Some(index);
                if new {
                    self.last_period = Some(index);
                }
                new
            }
        };
        let arrives = tick + self.command_lag_ticks;
        if sends {
            self.in_flight
                .push_back((arrives, Message::Targets(targets)));
        }
        if let Some(action) = gripper {
            self.in_flight
                .push_back((arrives, Message::Gripper(action)));
        }
    }

    /// The next command that has reached the robot by base tick `tick`, in the order sent
    /// (`None`: no more; the robot holds the last targets).
    pub fn receive(&mut self, tick: u64) -> Option<Message> {
        if self.in_flight.front()?.0 > tick {
            return None;
        }
        self.in_flight.pop_front().map(|(_, message)| message)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::FrameTarget;
    use crate::sim::Side;

    fn view(x: f64) -> RemoteView {
        RemoteView {
            eye: Vector3::new(x, 0.0, 0.0),
            ..RemoteView::blank(DVector::zeros(3))
        }
    }

    fn link(video_s: f64, command_s: f64, rate: Option<f64>) -> Link {
        let spec = LinkSpec {
            video_latency_s: video_s,
            command_latency_s: command_s,
            command_rate_hz: rate,
            ..LinkSpec::INSTANT
        };
        Link::new(&spec, 1e-3, 5, view(-1.0))
    }

    fn targets(x: f64) -> IkTargets {
        let target = FrameTarget {
            position: Some(Vector3::new(x, 0.0, 0.0)),
            ..FrameTarget::default()
        };
        IkTargets::palm(Side::Left, target)
    }

    fn x_of(t: &IkTargets) -> f64 {
        t.palm_of(Side::Left).and_then(|f| f.position).unwrap().x
    }

    /// The view shown at control tick k is the one captured at k − τ_v (the first before).
    #[test]
    fn the_station_shows_the_view_of_t_minus_the_video_latency() {
        for lag_s in [0.0, 0.005, 0.14, 0.3] {
            let mut link = link(lag_s, 0.0, None);
            let lag = (lag_s / 1e-3_f64).round() as u64;
            for tick in (0..2000).step_by(5) {
                let shown = link.capture(tick, |v| v.eye.x = tick as f64).eye.x;
                let expected = tick.saturating_sub(lag) / 5 * 5;
                assert_eq!(shown, expected as f64, "lag {lag_s} s, tick {tick}");
            }
        }
    }

    /// The stream sends once a period and the robot holds each target until the next; every
    /// command arrives τ_c after it was sent.
    #[test]
    fn the_stream_holds_each_command_for_its_period_and_delivers_it_late() {
        let mut link = link(0.0, 0.05, Some(10.0));
        let mut held = None;
        for tick in (0..3000).step_by(5) {
            link.send(tick, targets(tick as f64), None);
            while let Some(message) = link.receive(tick) {
                if let Message::Targets(t) = message {
                    held = Some(x_of(&t));
                }
            }
            if tick < 50 {
                assert_eq!(held, None, "nothing arrives before τ_c (tick {tick})");
            } else {
                let sent = (tick - 50) / 100 * 100;
                assert_eq!(held, Some(sent as f64), "tick {tick}");
            }
        }
    }

    /// Gripper commands are events: none is lost between the stream's sends, and each
    /// arrives τ_c after it was made, in order.
    #[test]
    fn gripper_commands_arrive_late_in_order_and_none_is_lost() {
        let mut link = link(0.0, 0.12, Some(10.0));
        let mut arrived = Vec::new();
        for tick in (0..1000).step_by(5) {
            let action = match tick {
                15 => Some(GripperAction::Close),
                20 => Some(GripperAction::Open),
                35 => Some(GripperAction::Close),
                _ => None,
            };
            link.send(tick, targets(0.0), action);
            while let Some(message) = link.receive(tick) {
                if let Message::Gripper(a) = message {
                    arrived.push((tick, a));
                }
            }
        }
        assert_eq!(
            arrived,
            [
                (135, GripperAction::Close),
                (140, GripperAction::Open),
                (155, GripperAction::Close)
            ]
        );
    }

    /// No latency and no stream rate: every command arrives at the tick it is made.
    #[test]
    fn an_instant_link_is_the_identity() {
        let mut link = link(0.0, 0.0, None);
        for tick in (0..500).step_by(5) {
            assert_eq!(
                link.capture(tick, |v| v.eye.x = tick as f64).eye.x,
                tick as f64
            );
            link.send(tick, targets(tick as f64), Some(GripperAction::Close));
            let Some(Message::Targets(t)) = link.receive(tick) else {
                panic!("the targets arrive at once");
            };
            assert_eq!(x_of(&t), tick as f64);
            assert_eq!(
                link.receive(tick),
                Some(Message::Gripper(GripperAction::Close))
            );
            assert_eq!(link.receive(tick), None);
        }
    }
}
