//! `soak fuzz`: structured random inputs for every decoder that reads bytes
//! from outside, on stable Rust (no libFuzzer needed). Each target starts from
//! valid seeds (an encoded cloud, parameter events, every built-in scene, a real
//! recording) and mutates them: bit flips, bytes and 32-bit words set to edge
//! values (0, 1, 0x7f, 0x80, 0xff, 2³¹, 2³² − 1, lengths near the input size),
//! cuts, repeats and splices. Every input runs under `catch_unwind`; a panic is
//! a crash, saved to `--crashes DIR` with its target and seed, and the run fails.
//! A watchdog stops the run when one input takes longer than 10 s (a hang), and
//! names its seed.
//!
//! Targets: `point_cloud` (CDR → bounded PointCloud2 → checked reader → control
//! particles), `parameters` (CDR → ParameterEvent → value and range checks),
//! `scene` (TOML → checked scene; instantiated for one input in a thousand
//! that parses), `mcap` (the readers of `soak replay` and `soak recover`).

use crate::mcap::{recover, replay};
use crate::refusal::check_parameter_change;
use crate::{cdr, cloud, control_input, scene_arg};
use anyhow::{anyhow, Result};
use clap::{Args, ValueEnum};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use soak_core::params::ParameterSpec;
use soak_msgs::rcl_interfaces::{Parameter, ParameterEvent, ParameterValue};
use soak_msgs::BoundedCloud;
use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Target {
    PointCloud,
    Parameters,
    Scene,
    Mcap,
}

#[derive(Args, Debug, Clone)]
pub struct FuzzArgs {
    /// Decoders to fuzz (all when none is named).
    #[arg(value_enum)]
    pub targets: Vec<Target>,
    /// Inputs per decoder.
    #[arg(long, default_value_t = 100_000)]
    pub inputs: u64,
    /// Seed of the first input (input k uses seed + k, so any crash can be replayed alone).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Where crashing inputs are written.
    #[arg(long, default_value = "fuzz-crashes")]
    pub crashes: PathBuf,
}

/// What one target's run found.
#[derive(Debug, Clone)]
pub struct FuzzReport {
    pub target: Target,
    pub inputs: u64,
    pub crashes: u64,
    /// Inputs the decoder accepted (the rest were refused with an error).
    pub accepted: u64,
    pub seconds: f64,
}

pub fn fuzz(args: &FuzzArgs) -> Result<Vec<FuzzReport>> {
    let targets = if args.targets.is_empty() { Target::value_variants().to_vec() } else { args.targets.clone() };
    // Panics are counted, not printed a million times.
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let reports = targets.iter().map(|&t| run_target(t, args)).collect::<Result<Vec<_>>>();
    std::panic::set_hook(hook);
    reports
}

/// Longest an input may take before it counts as a hang.
const HANG_S: u64 = 10;

fn run_target(target: Target, args: &FuzzArgs) -> Result<FuzzReport> {
    let corpus = Corpus::new(target)?;
    let (crashes, accepted) = (AtomicU64::new(0), AtomicU64::new(0));
    let start = Instant::now();
    // Per worker: the seed it is on and when it started it (ms since `start`, 0: idle).
    let workers = rayon::current_num_threads() + 1;
    let busy: Vec<(AtomicU64, AtomicU64)> = (0..workers).map(|_| (AtomicU64::new(0), AtomicU64::new(0))).collect();
    let done = std::sync::atomic::AtomicBool::new(false);
    let seconds = std::thread::scope(|scope| {
        scope.spawn(|| {
            while !done.load(Ordering::Acquire) {
                std::thread::sleep(std::time::Duration::from_millis(20));
                let now = start.elapsed().as_millis() as u64;
                for (seed, since) in &busy {
                    let since = since.load(Ordering::Acquire);
                    if since > 0 && now.saturating_sub(since) > HANG_S * 1000 {
                        eprintln!(
                            "soak fuzz: {target:?} input of seed {} has run for over {HANG_S} s (a hang); \
                             `soak fuzz {} --inputs 1 --seed {0}` repeats it",
                            seed.load(Ordering::Acquire),
                            format!("{target:?}").to_lowercase()
                        );
                        std::process::exit(3);
                    }
                }
            }
        });
        let result = run_inputs(&corpus, args, &busy, start, &crashes, &accepted);
        done.store(true, Ordering::Release);
        result.map(|()| start.elapsed().as_secs_f64())
    })?;
    let report = FuzzReport {
        target,
        inputs: args.inputs,
        crashes: crashes.into_inner(),
        accepted: accepted.into_inner(),
        seconds,
    };
    Ok(report)
}

fn run_inputs(
    corpus: &Corpus,
    args: &FuzzArgs,
    busy: &[(AtomicU64, AtomicU64)],
    start: Instant,
    crashes: &AtomicU64,
    accepted: &AtomicU64,
) -> Result<()> {
    let target = corpus.target;
    (0..args.inputs).into_par_iter().try_for_each(|k| -> Result<()> {
        let seed = args.seed.wrapping_add(k);
        let input = corpus.mutated(seed);
        let (worker_seed, since) =
            &busy[rayon::current_thread_index().map_or(busy.len() - 1, |i| i.min(busy.len() - 1))];
        worker_seed.store(seed, Ordering::Release);
        since.store(start.elapsed().as_millis() as u64 + 1, Ordering::Release);
        let outcome = std::panic::catch_unwind(|| corpus.decode(&input, seed));
        since.store(0, Ordering::Release);
        match outcome {
            Ok(true) => {
                accepted.fetch_add(1, Ordering::Relaxed);
            }
            Ok(false) => {}
            Err(_) => {
                crashes.fetch_add(1, Ordering::Relaxed);
                std::fs::create_dir_all(&args.crashes)?;
                let name = format!("{target:?}-{seed}.bin").to_lowercase();
                std::fs::write(args.crashes.join(name), &input)?;
            }
        }
        Ok(())
    })
}

/// A target's seeds and what it decodes.
struct Corpus {
    target: Target,
    seeds: Vec<Vec<u8>>,
    /// For the parameter checks.
    specs: Vec<ParameterSpec>,
}

impl Corpus {
    fn new(target: Target) -> Result<Self> {
        let small_scene = scene_arg::load("dam_break", &["solver.particle_spacing_m=0.2".into()])?;
        let sim = small_scene.instantiate().map_err(|e| anyhow!("{e}"))?;
        let specs = sim.parameters();
        let seeds = match target {
            Target::PointCloud => {
                vec![cdr::encode_point_cloud(&cloud::live_cloud(&sim)), cdr::encode_point_cloud(&control_cloud())]
            }
            Target::Parameters => parameter_seeds(&specs)?,
            Target::Scene => {
                soak_core::scene::BUILTIN_SCENES.iter().map(|(_, text)| text.as_bytes().to_vec()).collect()
            }
            Target::Mcap => vec![small_recording(&small_scene, sim)?],
        };
        Ok(Self { target, seeds, specs })
    }

    fn mutated(&self, seed: u64) -> Vec<u8> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut input = self.seeds[rng.gen_range(0..self.seeds.len())].clone();
        for _ in 0..rng.gen_range(1..=4) {
            mutate(&mut input, &self.seeds, &mut rng);
        }
        input
    }

    /// Runs the decoder; true when it accepted the input.
    fn decode(&self, input: &[u8], seed: u64) -> bool {
        match self.target {
            Target::PointCloud => {
                match cdr::decode::<BoundedCloud<{ control_input::DEFAULT_MAX_CONTROL_PARTICLES }>>(input) {
                    Ok(BoundedCloud::Kept(cloud)) => {
                        let domain = soak_core::geometry::domain::Domain::around([soak_core::Vec3::zeros()]);
                        control_input::parse(&cloud, control_input::DEFAULT_MAX_CONTROL_PARTICLES, Some(&domain))
                            .is_ok()
                    }
                    _ => false,
                }
            }
            Target::Parameters => match cdr::decode::<ParameterEvent>(input) {
                Ok(event) => event.changed_parameters.iter().chain(&event.new_parameters).all(|p| {
                    crate::ros::from_message(&p.value)
                        .map_err(|_| ())
                        .and_then(|v| check_parameter_change(&self.specs, &p.name, v).map_err(|_| ()))
                        .is_ok()
                }),
                Err(_) => false,
            },
            Target::Scene => {
                let Ok(text) = std::str::from_utf8(input) else { return false };
                match soak_core::Scene::parse(text, "fuzz.toml") {
                    // Building a scene costs milliseconds: one parsed input in a thousand.
                    Ok(scene) if seed.is_multiple_of(1000) && scene_is_small(&scene) => scene.instantiate().is_ok(),
                    Ok(_) => true,
                    Err(_) => false,
                }
            }
            Target::Mcap => {
                // Any outcome but a panic is a pass: these readers' results do not matter here.
                let _ = replay::recorded_scene(input);
                let read = replay::recorded_messages(input).is_ok_and(|r| r.counts().0 > 0);
                let _ = recover::recover_into(input, std::io::Cursor::new(Vec::new()));
                read
            }
        }
    }
}

/// Whether a fuzzed scene is cheap to build (its spacing is not tiny).
fn scene_is_small(scene: &soak_core::Scene) -> bool {
    soak_core::real_to_f64(scene.solver.base.particle_spacing_m.get()) >= 0.05
}

/// A control cloud with every optional field.
fn control_cloud() -> soak_msgs::sensor_msgs::PointCloud2 {
    use soak_msgs::{CloudWriter, FieldType};
    let names = ["x", "y", "z", "vx", "vy", "vz", "strength", "radius"];
    let fields: Vec<(&str, FieldType)> = names.iter().map(|n| (*n, FieldType::F32)).collect();
    let mut w = CloudWriter::new(&fields, 3);
    for (k, name) in names.iter().enumerate() {
        w.column_f32(name, [0.1 * k as f32, 0.2, 0.3]);
    }
    w.finish(Default::default())
}

fn parameter_seeds(specs: &[ParameterSpec]) -> Result<Vec<Vec<u8>>> {
    let event = |parameters: Vec<Parameter>| ParameterEvent {
        node: "/fuzz".into(),
        changed_parameters: parameters,
        ..Default::default()
    };
    let doubles =
        specs.iter().take(4).map(|s| Parameter { name: s.name.clone(), value: ParameterValue::double(0.5) }).collect();
    let string = Parameter {
        name: "solver.cfl_factor".into(),
        value: ParameterValue { kind: 4, string_value: "0.5".into(), ..Default::default() },
    };
    [event(doubles), event(vec![string])].iter().map(cdr::encode).collect()
}

/// A real recording of a few frames of `scene` (built as `sim`).
fn small_recording(scene: &soak_core::Scene, mut sim: soak_core::Simulation) -> Result<Vec<u8>> {
    let dir = std::env::temp_dir().join(format!("soak-fuzz-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    let path = dir.join("seed.mcap");
    let options = crate::outputs::OutputOptions {
        export_dir: None,
        record: Some(path.clone()),
        on_record_error: Default::default(),
        ros: None,
        rerun: Default::default(),
        grains: 0,
        surface: Default::default(),
        frame_interval_s: 0.0,
        live_hz: 0.0,
    };
    let mut outputs = crate::outputs::Outputs::open(options, scene, &sim)?;
    for _ in 0..3 {
        outputs.frame(&sim)?;
        sim.step().map_err(|e| anyhow!("{e}"))?;
    }
    outputs.close()?;
    let bytes = std::fs::read(&path)?;
    let _ = std::fs::remove_dir_all(&dir);
    Ok(bytes)
}

/// One random change of `input`.
fn mutate(input: &mut Vec<u8>, seeds: &[Vec<u8>], rng: &mut ChaCha8Rng) {
    let len = input.len();
    let at = |rng: &mut ChaCha8Rng| if len == 0 { 0 } else { rng.gen_range(0..len) };
    match rng.gen_range(0..8) {
        0 if len > 0 => {
            let k = at(rng);
            input[k] ^= 1 << rng.gen_range(0..8);
        }
        1 if len > 0 => {
            let k = at(rng);
            input[k] = [0u8, 1, 0x7f, 0x80, 0xff][rng.gen_range(0..5)];
        }
        2 if len >= 4 => {
            // A 32-bit word (a length, a count, an offset) set to an edge value.
            let k = rng.gen_range(0..=len - 4) & !3;
            let edge = [0u32, 1, 2, 0x7fff_ffff, 0x8000_0000, 0xffff_ffff, len as u32, len as u32 + 1, 10_000_001];
            input[k..k + 4].copy_from_slice(&edge[rng.gen_range(0..edge.len())].to_le_bytes());
        }
        3 => input.truncate(at(rng)),
        4 if len > 0 => {
            // Repeat a piece.
            let (a, b) = (at(rng), at(rng));
            let (a, b) = (a.min(b), a.max(b).min(a + 4096));
            let piece = input[a..b].to_vec();
            let k = at(rng);
            input.splice(k..k, piece);
        }
        5 if len > 0 => {
            // Remove a piece.
            let (a, b) = (at(rng), at(rng));
            input.drain(a.min(b)..a.max(b));
        }
        6 => {
            // Splice the tail of another seed.
            let other = &seeds[rng.gen_range(0..seeds.len())];
            if !other.is_empty() {
                let (k, from) = (at(rng), rng.gen_range(0..other.len()));
                input.truncate(k);
                input.extend_from_slice(&other[from..]);
            }
        }
        _ => {
            let k = at(rng);
            input.insert(k, rng.gen());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_short_pass_over_every_decoder_finds_no_crash_and_accepts_some_inputs() {
        let args =
            FuzzArgs { targets: vec![], inputs: 300, seed: 7, crashes: std::env::temp_dir().join("soak-fuzz-test") };
        for report in fuzz(&args).unwrap() {
            assert_eq!(report.crashes, 0, "{report:?}");
            // The mutations are not all fatal: some inputs still decode, so the decoders' inner checks run too.
            assert!(report.accepted > 0 && report.accepted < report.inputs, "{report:?}");
        }
    }
}
