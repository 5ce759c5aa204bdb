//! The live view of a running trial: [`LiveView`] serves the recording's topics
//! ([`super::stream`]) over the Foxglove SDK's WebSocket server (`foxglove.websocket.v1`), sample
//! by sample as the trial keeps them, so the Foxglove app shows the robot, the ghosts, the door
//! and the splines while the trial runs.
//!
//! The scene entities are sent once when they change; a viewer that subscribes later is sent
//! the last of each ([`super::stream::LATCHED`]) from the subscription callback, so it draws
//! the robot it would otherwise have missed. The view does not change the trial: it reads the
//! samples the trial keeps anyway and, at real-time pace, sleeps between them.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use foxglove::websocket::{ChannelView, Client, ServerListener};
use foxglove::{Context, PartialMetadata, WebSocketServerHandle};

use super::scene::{RecordError, SceneModel, TopicSummary};
use super::stream::{Latch, SceneStream, TOPICS};
use crate::runtime::{SceneTrack, TrialObserver, TrialSample};

/// How fast the live view lets the trial run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LivePace {
    /// One simulated second per wall second (the trial waits when it runs ahead).
    RealTime,
    /// As fast as the trial runs.
    Fast,
}

/// Where and how to serve a live view.
#[derive(Debug, Clone, PartialEq)]
pub struct LiveOptions {
    pub host: String,
    /// 0: any free port.
    pub port: u16,
    pub pace: LivePace,
}

/// The default address, Foxglove's: `127.0.0.1:8765`.
pub const DEFAULT_LIVE_ADDR: &str = "127.0.0.1:8765";

/// Subscription callbacks: who has subscribed, and the last scene entities to send a late
/// subscriber.
struct Listener {
    latch: Arc<Latch>,
    context: Arc<Context>,
    subscribed: AtomicBool,
    clients: AtomicUsize,
}

impl ServerListener for Listener {
    fn on_subscribe(&self, client: Client, channel: ChannelView) {
        self.subscribed.store(true, Ordering::SeqCst);
        let Some(topic) = TOPICS.iter().position(|(t, _)| *t == channel.topic()) else {
            return;
        };
        let last = self
            .latch
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .get(topic)
            .cloned()
            .flatten();
        if let (Some((bytes, log_time)), Some(raw)) =
            (last, self.context.get_channel_by_topic(channel.topic()))
        {
            raw.log_with_meta_to_sink(
                &bytes,
                PartialMetadata {
                    log_time: Some(log_time),
                },
                client.sink_id(),
            );
        }
    }

    fn on_client_connect(&self) {
        self.clients.fetch_add(1, Ordering::SeqCst);
    }

    fn on_client_disconnect(&self) {
        self.clients.fetch_sub(1, Ordering::SeqCst);
    }
}

/// A WebSocket server showing one trial as it runs (module docs); the trial's observer.
pub struct LiveView<'a> {
    host: String,
    server: Option<WebSocketServerHandle>,
    listener: Arc<Listener>,
    stream: SceneStream<'a>,
    pace: LivePace,
    /// Wall clock at the first sample, and its simulated time.
    started: Option<(Instant, f64)>,
    error: Option<RecordError>,
}

impl<'a> LiveView<'a> {
    /// Starts the server at `options`' address for the scene of `scene_model`.
    pub fn start(
        scene_model: &'a SceneModel<'a>,
        options: &LiveOptions,
    ) -> Result<LiveView<'a>, RecordError> {
        let context = Context::new();
        let latch: Arc<Latch> = Arc::new(Mutex::new(Default::default()));
        let listener = Arc::new(Listener {
            latch: latch.clone(),
            context: context.clone(),
            subscribed: AtomicBool::new(false),
            clients: AtomicUsize::new(0),
        });
        let mut stream = SceneStream::new(&context, scene_model)?;
        stream.latch_into(latch);
        let server = context
            .websocket_server()
            .name("teleassist")
            .bind(options.host.clone(), options.port)
            .listener(listener.clone())
            .start_blocking()?;
        Ok(LiveView {
            host: options.host.clone(),
            server: Some(server),
            listener,
            stream,
            pace: options.pace,
            started: None,
            error: None,
        })
    }

    /// The server's address, `ws://host:port`.
    pub fn url(&self) -> String {
        let port = self.server.as_ref().map_or(0, WebSocketServerHandle::port);
        format!("ws://{}:{port}", self.host)
    }

    /// Waits up to `timeout_s` for a viewer's first subscription; whether one came. A viewer
    /// subscribes to its topics one message after another: a short grace lets the rest of the
    /// batch land before the first sample.
    pub fn wait_for_viewer(&self, timeout_s: f64) -> bool {
        let deadline = Instant::now() + Duration::from_secs_f64(timeout_s.max(0.0));
        while !self.listener.subscribed.load(Ordering::SeqCst) {
            if Instant::now() >= deadline {
                return false;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        std::thread::sleep(Duration::from_millis(250));
        true
    }

    /// Ends the view: waits up to `linger_s` for the viewers to leave, then stops the server.
    /// What was served, per topic, or the first error of the stream.
    pub fn finish(mut self, linger_s: f64) -> Result<Vec<TopicSummary>, RecordError> {
        let deadline = Instant::now() + Duration::from_secs_f64(linger_s.max(0.0));
        while self.listener.clients.load(Ordering::SeqCst) > 0 && Instant::now() < deadline {
            std::thread::sleep(Duration::from_millis(20));
        }
        if let Some(server) = self.server.take() {
            server.stop().wait_blocking();
        }
        match self.error.take() {
            Some(e) => Err(e),
            None => Ok(self.stream.topics()),
        }
    }
}

impl TrialObserver for LiveView<'_> {
    fn sample(&mut self, history: &[TrialSample], scene: Option<&SceneTrack>) {
        let (Some(scene), Some(last)) = (scene, history.last()) else {
            return;
        };
        if self.error.is_some() {
            return;
        }
        if let Err(e) = self.stream.emit(history.len() - 1, history, scene) {
            self.error = Some(e);
            return;
        }
        let (wall0, sim0) = *self.started.get_or_insert((Instant::now(), last.time_s));
        if self.pace == LivePace::RealTime {
            let due = wall0 + Duration::from_secs_f64((last.time_s - sim0).max(0.0));
            if let Some(wait) = due.checked_duration_since(Instant::now()) {
                std::thread::sleep(wait);
            }
        }
    }
}
