//! The mesher's thread: it takes frames' particle clouds, meshes them with its
//! own small rayon pool (on idle CPU time only, so the simulation keeps its
//! cores) and hands the meshes to Rerun, `/soak/surface`, PLY files and the
//! recording. The simulation never waits for it: a frame offered while it is
//! busy replaces the one waiting, and the replaced one is counted as dropped
//! (`surface.dropped_frames`). With `--export-mesh` or `--record-surface`
//! every frame is meshed instead: frames queue (up to [`LOSSLESS_QUEUE`],
//! past which the simulation does wait) and the run's end waits for the last.

use super::markers::marker_array;
use crate::rerun_view::RerunSurfaces;
use crate::ros::SurfaceOutlet;
use anyhow::{Context, Result};
use soak_msgs::sensor_msgs::PointCloud2;
use soak_msgs::visualization_msgs::MarkerArray;
use soak_surface::{Mesher, SurfaceParticles};
use std::collections::VecDeque;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::thread::JoinHandle;
use std::time::Instant;

/// Frames that may wait for the mesher when every frame is meshed.
pub const LOSSLESS_QUEUE: usize = 16;

/// One frame to mesh.
pub struct SurfaceJob {
    pub particles: Arc<PointCloud2>,
    /// The output frame's index (the PLY files' number).
    pub frame: usize,
    pub step: Option<i64>,
}

/// Where the meshes go.
#[derive(Default)]
pub struct SurfaceSinks {
    pub rerun: Option<RerunSurfaces>,
    pub ros: Option<SurfaceOutlet>,
    pub export_dir: Option<PathBuf>,
    /// Keep each frame's markers for the recording (`--record-surface`).
    pub record: bool,
}

impl SurfaceSinks {
    /// Whether every frame must be meshed (files and recordings keep them all).
    fn lossless(&self) -> bool {
        self.export_dir.is_some() || self.record
    }
}

/// What the mesher has done, for `/soak/stats`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SurfaceCounters {
    pub meshed_frames: u64,
    pub dropped_frames: u64,
    /// Wall time of the last frame's meshes (ms).
    pub last_ms: f64,
    pub failures: u64,
}

#[derive(Default)]
struct Queue {
    jobs: VecDeque<SurfaceJob>,
    closed: bool,
    counters: SurfaceCounters,
    /// The markers made for the recording, with their frame's time, not yet taken.
    recorded: Vec<(u64, MarkerArray)>,
}

struct Shared {
    queue: Mutex<Queue>,
    /// Signalled when a job arrives, when one is taken, and on close.
    changed: Condvar,
}

impl Shared {
    fn lock(&self) -> std::sync::MutexGuard<'_, Queue> {
        self.queue.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
    }
}

/// The running mesher.
pub struct SurfaceWorker {
    shared: Arc<Shared>,
    thread: Option<JoinHandle<()>>,
    lossless: bool,
    /// Whether some output takes every frame's meshes (Rerun, files, the recording).
    wants_always: bool,
    /// Whether a node subscribes to `/soak/surface`, when there is a ROS node.
    ros_listeners: Option<Arc<AtomicBool>>,
}

impl SurfaceWorker {
    /// Starts the mesher's thread with a pool of `threads`; every frame is
    /// meshed when the sinks keep files or a recording.
    pub fn start(mesher: Mesher, sinks: SurfaceSinks, threads: usize, share: f64) -> Result<Self> {
        let lossless = sinks.lossless();
        Self::start_with(mesher, sinks, threads, lossless, share)
    }

    /// [`Self::start`], with every frame meshed if `lossless`. Otherwise the
    /// mesher is busy at most `share` of the wall time (in (0, 1]): after a
    /// frame that took t it rests t (1/share − 1), and frames offered
    /// meanwhile replace each other. Even on idle CPU time alone its work slowed
    /// the 16k dam break by a third on this 2-core machine (docs/models.md).
    pub fn start_with(mesher: Mesher, sinks: SurfaceSinks, threads: usize, lossless: bool, share: f64) -> Result<Self> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads.max(1))
            .thread_name(|i| format!("soak-mesher-{i}"))
            .start_handler(|_| lower_priority())
            .build()
            .context("starting the mesher's thread pool")?;
        let shared = Arc::new(Shared { queue: Mutex::new(Queue::default()), changed: Condvar::new() });
        let wants_always = sinks.rerun.is_some() || sinks.lossless();
        let ros_listeners = sinks.ros.as_ref().map(SurfaceOutlet::listener_flag);
        let worker_shared = shared.clone();
        let thread = std::thread::Builder::new()
            .name("soak-mesher".into())
            .spawn(move || {
                lower_priority();
                let rest_per_busy = if lossless { 0.0 } else { 1.0 / share.clamp(1e-3, 1.0) - 1.0 };
                run(&worker_shared, mesher, sinks, &pool, rest_per_busy)
            })
            .context("starting the mesher's thread")?;
        Ok(Self { shared, thread: Some(thread), lossless, wants_always, ros_listeners })
    }

    /// Whether a frame now would be meshed for anyone: Rerun, files, the
    /// recording, or a node subscribed to `/soak/surface`.
    pub fn wanted(&self) -> bool {
        self.wants_always || self.ros_listeners.as_ref().is_some_and(|flag| flag.load(Ordering::Acquire))
    }

    /// Hands a frame to the mesher without waiting (except past
    /// [`LOSSLESS_QUEUE`] frames when every frame is meshed).
    pub fn offer(&self, job: SurfaceJob) {
        let mut queue = self.shared.lock();
        if self.lossless {
            while queue.jobs.len() >= LOSSLESS_QUEUE && !queue.closed {
                queue = self.shared.changed.wait(queue).unwrap_or_else(|p| p.into_inner());
            }
        } else if queue.jobs.pop_front().is_some() {
            queue.counters.dropped_frames += 1;
        }
        queue.jobs.push_back(job);
        self.shared.changed.notify_all();
    }

    pub fn counters(&self) -> SurfaceCounters {
        self.shared.lock().counters
    }

    /// The markers finished for the recording since the last call, with their frames' times (ns).
    pub fn take_recorded(&self) -> Vec<(u64, MarkerArray)> {
        std::mem::take(&mut self.shared.lock().recorded)
    }

    /// Meshes what is queued (all of it when every frame is meshed; otherwise
    /// only the frame in hand), stops the thread, and gives its counters and
    /// the markers not yet taken for the recording.
    pub fn finish(mut self) -> (SurfaceCounters, Vec<(u64, MarkerArray)>) {
        self.stop();
        (self.counters(), self.take_recorded())
    }

    fn stop(&mut self) {
        {
            let mut queue = self.shared.lock();
            if !self.lossless {
                let waiting = queue.jobs.len() as u64;
                queue.jobs.clear();
                queue.counters.dropped_frames += waiting;
            }
            queue.closed = true;
            self.shared.changed.notify_all();
        }
        if self.thread.take().is_some_and(|t| t.join().is_err()) {
            eprintln!("soak: the mesher's thread panicked");
        }
    }
}

impl Drop for SurfaceWorker {
    fn drop(&mut self) {
        self.stop();
    }
}

/// The mesher's loop: one job at a time until closed and empty, resting
/// `rest_per_busy` seconds for each second of meshing.
fn run(shared: &Shared, mut mesher: Mesher, sinks: SurfaceSinks, pool: &rayon::ThreadPool, rest_per_busy: f64) {
    let mut rest_until = Instant::now();
    loop {
        let job = {
            let mut queue = shared.lock();
            loop {
                let resting = rest_until.checked_duration_since(Instant::now()).filter(|_| !queue.closed);
                if let Some(rest) = resting {
                    queue = shared.changed.wait_timeout(queue, rest).unwrap_or_else(|p| p.into_inner()).0;
                    continue;
                }
                if let Some(job) = queue.jobs.pop_front() {
                    shared.changed.notify_all();
                    break job;
                }
                if queue.closed {
                    return;
                }
                queue = shared.changed.wait(queue).unwrap_or_else(|p| p.into_inner());
            }
        };
        let started = Instant::now();
        let outcome = pool.install(|| mesh_and_send(&mut mesher, &sinks, &job));
        rest_until = Instant::now() + started.elapsed().mul_f64(rest_per_busy);
        let mut queue = shared.lock();
        match outcome {
            Ok(recorded) => {
                queue.counters.meshed_frames += 1;
                queue.counters.last_ms = started.elapsed().as_secs_f64() * 1e3;
                if let Some(markers) = recorded {
                    let time_ns = job.particles.header.stamp.as_nanos();
                    queue.recorded.push((time_ns, markers));
                }
            }
            Err(e) => {
                queue.counters.failures += 1;
                if queue.counters.failures == 1 {
                    eprintln!("soak: meshing frame {} failed: {e:#} (further failures are counted)", job.frame);
                }
            }
        }
    }
}

/// Meshes one frame and sends it on; returns the markers to record, if recording.
fn mesh_and_send(mesher: &mut Mesher, sinks: &SurfaceSinks, job: &SurfaceJob) -> Result<Option<MarkerArray>> {
    let particles = SurfaceParticles::of_cloud(&job.particles)?;
    let meshes = mesher.mesh(&particles)?;
    let header = &job.particles.header;
    if let Some(rerun) = &sinks.rerun {
        rerun.log(&meshes, header.stamp.as_secs_f64(), job.step).context("logging the surfaces to Rerun")?;
    }
    if let Some(dir) = &sinks.export_dir {
        for mesh in meshes.iter() {
            crate::ply::write_mesh(dir, job.frame, mesh)?;
        }
    }
    let listened = sinks.ros.as_ref().filter(|outlet| outlet.has_listeners());
    if listened.is_none() && !sinks.record {
        return Ok(None);
    }
    let markers = marker_array(&meshes, header);
    if let Some(outlet) = listened {
        // Best effort, like the clouds: a busy publisher skips this frame's markers.
        outlet.offer(markers.clone());
    }
    Ok(sinks.record.then_some(markers))
}

/// Runs the calling thread only on CPU time nothing else wants: Linux's
/// SCHED_IDLE policy, which a waking simulation thread preempts at once (a
/// nice value is not enough: at nice 19 the mesher still held each core for a
/// scheduler slice whenever the simulation's threads woke, and the 16k dam
/// break ran 34 % slower). Where that is refused, nice 19; elsewhere as it is.
fn lower_priority() {
    #[cfg(target_os = "linux")]
    // SAFETY: both calls change only the scheduling of the calling thread (pid 0, its own tid).
    unsafe {
        let param = libc::sched_param { sched_priority: 0 };
        if libc::sched_setscheduler(0, libc::SCHED_IDLE, &param) != 0 {
            let tid = libc::syscall(libc::SYS_gettid) as libc::id_t;
            libc::setpriority(libc::PRIO_PROCESS, tid, 19);
        }
    }
}
