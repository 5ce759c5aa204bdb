//! The assistance interface as a state machine (paper §III; DESIGN §5.5).
//!
//! ```text
//! Disengaged ──object detected──▶ Available ──assist button──▶ Armed ──motion started──▶ Generating
//!     ▲   ◀──object lost──┘                                                    ▲            │
//!     │                                                                        └──reject──┐ │ prediction
//!     │                                                                                   │ ▼ ready
//!     └──────────── exit (from any state) ───────── Done ◀── Affordance ◀── Executing ◀── Previewing
//!                                              end of template   end of ProMP     accept
//! ```
//!
//! The machine is pure logic: it is driven only by what the operator does (buttons, joystick
//! tilt) and by conclusions the robot draws from what it can know (an object with ProMPs is
//! detected; the operator's hand started moving; a task was recognized and its ProMP
//! conditioned). Those conclusions are computed elsewhere (perception, `promp`) and arrive as
//! [`Signal`]s. Every transition is an [`Event`] with its tick.
//!
//! Execution plays the predicted reference — the ProMP's samples, whose tail is blended into the
//! affordance template, then the template's — at a rate set by the joystick ([`Joystick`]):
//! proportionally (full tilt plays it at its recorded speed, half tilt at half, zero tilt holds
//! it still), or play/pause as IHMC's interface does (any forward tilt plays it at its recorded
//! speed). Progress is the fraction of the reference played; it never decreases.
//!
//! With [`AssistanceSpec::preview_plays_first`] (IHMC's interface: the ghost plays the
//! motion in real time before the operator can accept it), an accept while the preview is
//! still playing is ignored; the preview plays at the recorded speed from the moment it shows.

// How the interface behaves where systems differ: a scenario's `[assistance]` table.
pub use crate::scenario::{AssistanceSpec, Joystick};

/// The states of DESIGN §5.5.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum AssistState {
    /// Direct control ("kinematics streaming"): the robot follows the operator.
    Disengaged,
    /// An object with ProMPs is detected; the panel is shown.
    Available,
    /// The assist button was pressed; waiting for the operator to start moving.
    Armed,
    /// Motion detected: observations are being collected (the robot follows or idles).
    Generating,
    /// A task was recognized and its ProMP conditioned: the ghost previews it.
    Previewing,
    /// The operator accepted: the joystick plays the ProMP part of the reference.
    Executing,
    /// The reference has reached the affordance template (still joystick-driven).
    Affordance,
    /// The whole reference was played.
    Done,
}

/// What can happen to the machine besides the joystick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Signal {
    /// Perception sees an object that has ProMPs.
    ObjectDetected,
    /// That object is no longer seen.
    ObjectLost,
    /// The operator pressed the assist button.
    AssistPressed,
    /// The operator's hand started moving (the motion-start detector fired).
    MotionStarted,
    /// A task was recognized and its ProMP conditioned; the reference to preview and play.
    PredictionReady(ReferenceLength),
    /// Recognition is ambiguous so far: keep collecting (no transition, but logged).
    Ambiguous,
    /// The operator accepted the preview.
    Accept,
    /// The operator rejected the preview.
    Reject,
    /// The operator left the assistance.
    Exit,
}

/// The shape of the reference that execution plays.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReferenceLength {
    /// Samples of the ProMP part (its blended tail included).
    pub promp_samples: usize,
    /// Samples of the affordance template part (0: no template, as for punches).
    pub template_samples: usize,
    /// Reference samples played per control tick at full tilt (the recorded speed: sample rate
    /// of the reference over tick rate).
    pub samples_per_tick: f64,
}

impl ReferenceLength {
    fn total(&self) -> usize {
        self.promp_samples + self.template_samples
    }

    fn is_valid(&self) -> bool {
        self.total() > 0 && self.samples_per_tick.is_finite() && self.samples_per_tick > 0.0
    }
}

/// Why a transition happened.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Cause {
    Signal(Signal),
    /// Execution reached the end of the ProMP part.
    ReachedTemplate,
    /// Execution reached the end of the reference.
    ReachedEnd,
}

/// One transition of the machine.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Event {
    pub tick: u64,
    pub from: AssistState,
    pub to: AssistState,
    pub cause: Cause,
}

/// A signal that changed nothing, and why; returned so that the caller may log it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Ignored {
    /// The signal means nothing in this state (e.g. `Accept` while `Generating`).
    NotApplicable { state: AssistState, signal: Signal },
    /// A prediction with no samples or a non-positive playback rate.
    InvalidReference(ReferenceLength),
    /// An accept while the preview still plays ([`AssistanceSpec::preview_plays_first`]):
    /// the fraction of it shown so far.
    PreviewPlaying { shown: f64 },
}

/// The assistance interface (see the module documentation).
#[derive(Debug, Clone)]
pub struct AssistanceInterface {
    options: AssistanceSpec,
    state: AssistState,
    object_seen: bool,
    reference: Option<ReferenceLength>,
    /// Reference samples played, in `[0, total]`.
    played: f64,
    /// Reference samples the preview has shown, in `[0, total − 1]`.
    previewed: f64,
    events: Vec<Event>,
}

impl Default for AssistanceInterface {
    fn default() -> Self {
        AssistanceInterface::new()
    }
}

impl AssistanceInterface {
    pub fn new() -> AssistanceInterface {
        AssistanceInterface::with_options(AssistanceSpec::default())
    }

    pub fn with_options(options: AssistanceSpec) -> AssistanceInterface {
        AssistanceInterface {
            options,
            state: AssistState::Disengaged,
            object_seen: false,
            reference: None,
            played: 0.0,
            previewed: 0.0,
            // Room for a trial's worth of transitions, so that ticks do not allocate.
            events: Vec::with_capacity(64),
        }
    }

    pub fn state(&self) -> AssistState {
        self.state
    }

    /// Every transition so far, in order.
    pub fn events(&self) -> &[Event] {
        &self.events
    }

    /// The reference being previewed or played.
    pub fn reference(&self) -> Option<&ReferenceLength> {
        self.reference.as_ref()
    }

    /// Fraction of the reference played, in [0, 1] (0 before execution).
    pub fn progress(&self) -> f64 {
        match self.reference {
            Some(r) if r.is_valid() => (self.played / r.total() as f64).clamp(0.0, 1.0),
            _ => 0.0,
        }
    }

    pub fn options(&self) -> AssistanceSpec {
        self.options
    }

    /// While previewing, the fraction of the preview shown so far (1 at once unless the
    /// preview plays first); `None` in any other state.
    pub fn preview_shown(&self) -> Option<f64> {
        let reference = self
            .reference
            .filter(|_| self.state == AssistState::Previewing)?;
        if !self.options.preview_plays_first {
            return Some(1.0);
        }
        let last = reference.total().saturating_sub(1) as f64;
        Some(if last > 0.0 {
            (self.previewed / last).min(1.0)
        } else {
            1.0
        })
    }

    /// The reference sample to command now: a fractional index into the concatenated ProMP and
    /// template samples (interpolate between neighbours), while executing or in the template.
    pub fn reference_index(&self) -> Option<f64> {
        match self.state {
            AssistState::Executing | AssistState::Affordance | AssistState::Done => {
                let total = self.reference?.total();
                Some(self.played.min((total - 1) as f64))
            }
            _ => None,
        }
    }

    /// Applies a signal at `tick`; returns the transition, or why nothing happened.
    pub fn signal(&mut self, tick: u64, signal: Signal) -> Result<Option<Event>, Ignored> {
        use AssistState::*;
        match signal {
            Signal::ObjectDetected => self.object_seen = true,
            Signal::ObjectLost => self.object_seen = false,
            _ => {}
        }
        let not_applicable = Ignored::NotApplicable {
            state: self.state,
            signal,
        };
        let next = match (self.state, signal) {
            (_, Signal::Exit) if self.state != Disengaged => {
                self.reference = None;
                self.played = 0.0;
                Disengaged
            }
            (Disengaged, Signal::ObjectDetected) => Available,
            (Available, Signal::ObjectLost) => Disengaged,
            (Available, Signal::AssistPressed) => Armed,
            (Armed, Signal::MotionStarted) => Generating,
            (Generating, Signal::Ambiguous) => return Ok(None),
            (Generating, Signal::PredictionReady(reference)) => {
                if !reference.is_valid() {
                    return Err(Ignored::InvalidReference(reference));
                }
                self.reference = Some(reference);
                self.played = 0.0;
                self.previewed = 0.0;
                Previewing
            }
            (Previewing, Signal::Accept) => match self.preview_shown() {
                Some(shown) if shown < 1.0 => return Err(Ignored::PreviewPlaying { shown }),
                _ => Executing,
            },
            (Previewing, Signal::Reject) => {
                self.reference = None;
                Generating
            }
            // Seeing the object again while already in the assistance changes nothing, and
            // losing it keeps the last estimate (the assistance goes on with it).
            _ => return Err(not_applicable),
        };
        Ok(Some(self.transition(tick, next, Cause::Signal(signal))))
    }

    /// Advances the preview's play by one control tick (at the recorded speed); outside the
    /// preview it does nothing.
    pub fn advance_preview(&mut self) {
        if let Some(reference) = self
            .reference
            .filter(|_| self.state == AssistState::Previewing)
        {
            let last = reference.total().saturating_sub(1) as f64;
            self.previewed = (self.previewed + reference.samples_per_tick).min(last);
        }
    }

    /// Advances execution by one control tick with the joystick tilted by `tilt` (clamped to
    /// [0, 1]; NaN counts as 0), at the rate the [`Joystick`] gives it. Returns the transition
    /// if the played part crossed into the template or reached the end. Outside execution the
    /// tilt does nothing.
    pub fn advance(&mut self, tick: u64, tilt: f64) -> Option<Event> {
        let rate = self.options.joystick.rate(tilt);
        let reference = self.reference?;
        if !matches!(self.state, AssistState::Executing | AssistState::Affordance) {
            return None;
        }
        let total = reference.total() as f64;
        self.played = (self.played + rate * reference.samples_per_tick).min(total);
        // The last sample of the ProMP part is index promp_samples − 1; the template begins
        // once the play head passes it.
        let template_starts = reference.promp_samples.saturating_sub(1) as f64;
        // A tick that jumps over the whole template still passes through `Affordance` first;
        // the end is reached at the next call.
        if self.state == AssistState::Executing
            && reference.template_samples > 0
            && self.played > template_starts
        {
            return Some(self.transition(tick, AssistState::Affordance, Cause::ReachedTemplate));
        }
        if self.played >= total - 1.0 {
            self.played = total;
            return Some(self.transition(tick, AssistState::Done, Cause::ReachedEnd));
        }
        None
    }

    fn transition(&mut self, tick: u64, to: AssistState, cause: Cause) -> Event {
        let event = Event {
            tick,
            from: self.state,
            to,
            cause,
        };
        self.state = to;
        self.events.push(event);
        event
    }

    /// Whether the last object signal said an object is seen.
    pub fn object_seen(&self) -> bool {
        self.object_seen
    }
}

/// The transitions DESIGN §5.5 allows, as `(from, to)` pairs (exit to `Disengaged` from any
/// other state is allowed as well).
pub const ALLOWED_TRANSITIONS: [(AssistState, AssistState); 9] = [
    (AssistState::Disengaged, AssistState::Available),
    (AssistState::Available, AssistState::Disengaged),
    (AssistState::Available, AssistState::Armed),
    (AssistState::Armed, AssistState::Generating),
    (AssistState::Generating, AssistState::Previewing),
    (AssistState::Previewing, AssistState::Generating),
    (AssistState::Previewing, AssistState::Executing),
    (AssistState::Executing, AssistState::Affordance),
    (AssistState::Affordance, AssistState::Done),
];

/// Whether `from → to` is one of DESIGN §5.5's transitions (`Executing → Done` included, for a
/// reference without a template).
pub fn is_allowed_transition(from: AssistState, to: AssistState) -> bool {
    (to == AssistState::Disengaged && from != AssistState::Disengaged)
        || (from == AssistState::Executing && to == AssistState::Done)
        || ALLOWED_TRANSITIONS.contains(&(from, to))
}
