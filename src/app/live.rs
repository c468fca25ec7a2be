//! A live run: the loading test on a thread of its own, steered by commands and watched through
//! snapshots and events — what the GUI attaches to.
//!
//! The solver thread owns the model. Commands (play, pause, step N, reset, load a scene, change
//! the platen velocity or damping, set the speed, shut down) arrive over a channel. Snapshots go
//! out through a latest-value slot the solver never waits on: if the reader holds it at that
//! moment, that snapshot is skipped and the next one goes. Events — genesis stages, curve rows,
//! cracks, warnings, errors, the end of the test — go through an unbounded channel that never
//! drops one. A window that sleeps while nothing moves hands the thread a `Waker`, called
//! after each event and snapshot. Unless a parameter is changed mid-run, a live run is the
//! batch job's test step for step (tested): the GUI watches the same numbers the CLI writes.

use crate::dem::solver::{on_pool, Solver};
use crate::lab_test::ae::Crack;
use crate::lab_test::job::new_test;
use crate::lab_test::loading::{CurveRow, LabTest};
use crate::lab_test::measurement::{analyse, CompressionResults};
use crate::lab_test::snapshot::Snapshot;
use crate::lab_test::specimen::GenesisStage;
use crate::scene::Scene;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{channel, Receiver, RecvTimeoutError, Sender};
use std::sync::{Arc, Mutex, TryLockError};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Wakes whoever watches a live run (the GUI asks egui for a repaint).
pub type Waker = Box<dyn Fn() + Send + Sync>;

/// What the GUI asks of the solver thread.
#[derive(Debug, Clone)]
pub enum Request {
    Play,
    Pause,
    /// Run this many test steps, then pause.
    Step(u64),
    /// Build the current scene's specimen again and start the test over.
    Reset,
    /// Replace the scene (already validated) and build it.
    Load(Box<Scene>),
    /// Safe to change mid-run: the top platen's speed, m/s.
    SetPlatenVelocity(f64),
    /// Safe to change mid-run: the local damping coefficient.
    SetDamping(f64),
    SetSpeed(Speed),
    Shutdown,
}

/// How fast the solver runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Speed {
    /// Flat out; a snapshot about every `PUBLISH_INTERVAL`.
    Max,
    /// At most this many steps per displayed frame (~60 frames per second), for watching slowly.
    StepsPerFrame(u64),
}

/// A snapshot is published about this often while the solver runs flat out.
pub const PUBLISH_INTERVAL: Duration = Duration::from_millis(33);
const FRAME: Duration = Duration::from_millis(16);

/// What the solver thread reports. Every event is delivered.
#[derive(Debug, Clone)]
pub enum Event {
    Genesis(GenesisStage),
    /// The specimen is built and the test is at step 0.
    Ready {
        scene: Box<Scene>,
        particles: usize,
        bonds: usize,
        joints: usize,
    },
    /// A recorded row of the test curve.
    Row(CurveRow),
    /// Bonds broken since the last event.
    Cracks(Vec<Crack>),
    /// Solver throughput over the last stretch of steps, s per step.
    Rate {
        seconds_per_step: f64,
    },
    Playing(bool),
    Warning(String),
    Error(String),
    /// The test reached its stop rule.
    Finished(Box<CompressionResults>),
}

/// A value that a writer replaces and a reader takes, neither ever waiting for the other.
#[derive(Debug, Default)]
pub struct Latest<T> {
    slot: Mutex<Option<T>>,
    published: AtomicU64,
    skipped: AtomicU64,
}

impl<T> Latest<T> {
    /// Publishes `value` unless a reader holds the slot right now (then it is skipped; the next
    /// one will go). Returns whether it was published.
    pub fn publish(&self, value: T) -> bool {
        match self.slot.try_lock() {
            Ok(mut slot) => {
                *slot = Some(value);
                self.published.fetch_add(1, Ordering::Relaxed);
                true
            }
            Err(TryLockError::WouldBlock) | Err(TryLockError::Poisoned(_)) => {
                self.skipped.fetch_add(1, Ordering::Relaxed);
                false
            }
        }
    }

    /// Whether the reader has taken the last value (so a new one is worth making). False while
    /// the reader holds the slot.
    pub fn wanted(&self) -> bool {
        self.slot.try_lock().is_ok_and(|s| s.is_none())
    }

    /// Takes the newest value, if one came since the last take.
    pub fn take(&self) -> Option<T> {
        self.slot.lock().ok()?.take()
    }

    /// Values published, and skipped because the slot was held.
    pub fn counts(&self) -> (u64, u64) {
        (
            self.published.load(Ordering::Relaxed),
            self.skipped.load(Ordering::Relaxed),
        )
    }
}

/// The handle the GUI (or a test) holds.
pub struct LiveRun {
    commands: Sender<Request>,
    events: Receiver<Event>,
    pub snapshots: Arc<Latest<Snapshot>>,
    handle: Option<JoinHandle<()>>,
}

impl LiveRun {
    /// Starts the solver thread, which builds `scene` and waits, paused, at step 0.
    pub fn start(scene: Scene) -> LiveRun {
        Self::start_waking(scene, None)
    }

    /// `start`, with `waker` called on the solver thread after each event it sends and each
    /// snapshot it publishes.
    pub fn start_waking(scene: Scene, waker: Option<Waker>) -> LiveRun {
        let (commands, inbox) = channel();
        let (outbox, events) = channel();
        let snapshots = Arc::new(Latest::default());
        let slot = snapshots.clone();
        let handle = std::thread::Builder::new()
            .name("solver".into())
            .spawn(move || SolverThread::new(inbox, outbox, slot, waker).run(scene))
            .expect("the solver thread starts");
        LiveRun {
            commands,
            events,
            snapshots,
            handle: Some(handle),
        }
    }

    pub fn send(&self, command: Request) {
        // A closed channel means the thread has ended; its last events say why.
        let _ = self.commands.send(command);
    }

    /// Every event that arrived since the last call.
    pub fn events(&self) -> Vec<Event> {
        self.events.try_iter().collect()
    }

    /// Waits up to `timeout` for the next event.
    pub fn next_event(&self, timeout: Duration) -> Option<Event> {
        self.events.recv_timeout(timeout).ok()
    }
}

impl Drop for LiveRun {
    fn drop(&mut self) {
        let _ = self.commands.send(Request::Shutdown);
        if let Some(h) = self.handle.take() {
            // Genesis cannot be interrupted; a thread still in it is left to end with the process.
            if h.is_finished() {
                let _ = h.join();
            }
        }
    }
}

struct SolverThread {
    inbox: Receiver<Request>,
    outbox: Sender<Event>,
    slot: Arc<Latest<Snapshot>>,
    scene: Option<Scene>,
    test: Option<(LabTest, Solver)>,
    playing: bool,
    /// Steps left of a `Step(n)` command.
    stepping: u64,
    speed: Speed,
    cracks_sent: usize,
    waker: Option<Waker>,
}

impl SolverThread {
    fn new(
        inbox: Receiver<Request>,
        outbox: Sender<Event>,
        slot: Arc<Latest<Snapshot>>,
        waker: Option<Waker>,
    ) -> Self {
        Self {
            inbox,
            outbox,
            slot,
            scene: None,
            test: None,
            playing: false,
            stepping: 0,
            speed: Speed::Max,
            cracks_sent: 0,
            waker,
        }
    }

    fn emit(&self, e: Event) {
        self.send(e);
        self.wake();
    }

    /// Sends without waking: for a batch that wakes once at its end.
    fn send(&self, e: Event) {
        let _ = self.outbox.send(e);
    }

    fn wake(&self) {
        if let Some(w) = &self.waker {
            w();
        }
    }

    fn build(&mut self, scene: Scene) {
        let (outbox, waker) = (&self.outbox, &self.waker);
        let (test, solver) = new_test(
            &scene,
            &mut |stage| {
                let _ = outbox.send(Event::Genesis(stage));
                if let Some(w) = waker {
                    w();
                }
            },
            None,
        );
        self.slot.publish(test.snapshot());
        self.wake();
        let m = &test.specimen.model;
        self.emit(Event::Ready {
            scene: Box::new(scene.clone()),
            particles: m.particles.len(),
            bonds: m.bond_count(),
            joints: m.joints.len(),
        });
        self.scene = Some(scene);
        self.test = Some((test, solver));
        self.cracks_sent = 0;
        self.set_playing(false);
        self.stepping = 0;
    }

    fn set_playing(&mut self, on: bool) {
        if self.playing != on {
            self.playing = on;
            self.emit(Event::Playing(on));
        }
    }

    /// Applies one command; false to shut down.
    fn apply(&mut self, command: Request) -> bool {
        match command {
            Request::Play => {
                self.set_playing(self.test.as_ref().is_some_and(|(t, _)| t.stop.is_none()))
            }
            Request::Pause => {
                self.set_playing(false);
                self.stepping = 0;
            }
            Request::Step(n) => self.stepping += n,
            Request::Reset => {
                if let Some(scene) = self.scene.clone() {
                    self.build(scene);
                }
            }
            Request::Load(scene) => self.build(*scene),
            Request::SetPlatenVelocity(v) => {
                if let Some((t, _)) = &mut self.test {
                    t.loading.platen_velocity_m_s = v;
                }
            }
            Request::SetDamping(d) => {
                if let Some((t, _)) = &mut self.test {
                    t.specimen.model.damping = d;
                }
            }
            Request::SetSpeed(s) => self.speed = s,
            Request::Shutdown => return false,
        }
        true
    }

    fn run(mut self, scene: Scene) {
        self.build(scene);
        loop {
            let busy = self.playing || self.stepping > 0;
            // Paused: wait for a command. Running: take whatever has come, then step.
            let first = if busy {
                self.inbox.try_recv().ok()
            } else {
                match self.inbox.recv_timeout(Duration::from_millis(200)) {
                    Ok(c) => Some(c),
                    Err(RecvTimeoutError::Timeout) => continue,
                    Err(RecvTimeoutError::Disconnected) => return,
                }
            };
            if let Some(c) = first {
                if !self.apply(c) {
                    return;
                }
                let more: Vec<Request> = self.inbox.try_iter().collect();
                for c in more {
                    if !self.apply(c) {
                        return;
                    }
                }
                continue;
            }
            self.advance();
        }
    }

    /// Runs one stretch of steps (one frame's worth, or ~`PUBLISH_INTERVAL` flat out), sends its
    /// rows and cracks, and publishes a snapshot.
    fn advance(&mut self) {
        let Some((test, solver)) = &mut self.test else {
            self.set_playing(false);
            self.stepping = 0;
            return;
        };
        let t0 = Instant::now();
        let budget = match self.speed {
            Speed::Max => u64::MAX,
            Speed::StepsPerFrame(n) => n.max(1),
        };
        let (stepping, playing, speed) = (&mut self.stepping, self.playing, self.speed);
        // The stretch runs on a pool thread (`on_pool`): it waits for nothing.
        let (steps, rows) = on_pool(|| {
            let mut steps = 0u64;
            let mut rows = Vec::new();
            while test.stop.is_none() && steps < budget {
                if let Some(row) = test.step(solver) {
                    rows.push(row);
                }
                steps += 1;
                if *stepping > 0 {
                    *stepping -= 1;
                    if *stepping == 0 && !playing {
                        break;
                    }
                }
                // Flat out: check the clock every 64 steps only.
                if speed == Speed::Max
                    && steps.is_multiple_of(64)
                    && t0.elapsed() >= PUBLISH_INTERVAL
                {
                    break;
                }
            }
            (steps, rows)
        });
        let elapsed = t0.elapsed();
        let new_cracks = test.cracks[self.cracks_sent..].to_vec();
        self.cracks_sent = test.cracks.len();
        let finished = test.stop.is_some();
        // A snapshot costs a pass over the model: make one only when the last one was taken (a
        // window drawing 4 frames a second takes 4), and always at a pause or the end.
        let pausing = finished || (self.stepping == 0 && !self.playing);
        let snapshot = (pausing || self.slot.wanted()).then(|| test.snapshot());
        let results = finished.then(|| analyse(&test.record()));
        // One wake for the stretch's rows, cracks, rate and snapshot.
        for row in rows {
            self.send(Event::Row(row));
        }
        if !new_cracks.is_empty() {
            self.send(Event::Cracks(new_cracks));
        }
        if steps > 0 {
            self.send(Event::Rate {
                seconds_per_step: elapsed.as_secs_f64() / steps as f64,
            });
        }
        if let Some(s) = snapshot {
            self.slot.publish(s);
        }
        self.wake();
        if let Some(r) = results {
            if let Some(scene) = &self.scene {
                for w in r.warnings(&scene.loading) {
                    self.emit(Event::Warning(w));
                }
            }
            self.emit(Event::Finished(Box::new(r)));
            self.set_playing(false);
            self.stepping = 0;
        }
        if let Speed::StepsPerFrame(_) = self.speed {
            if let Some(rest) = FRAME.checked_sub(elapsed) {
                std::thread::sleep(rest);
            }
        }
    }
}
