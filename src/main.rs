//! The `quadnav` command-line tool. With no arguments it runs the thesis's chapter 6: every
//! built-in scene flown by its set of controllers, a summary table printed and everything
//! written under `./quadnav-out/`.

use clap::{Parser, Subcommand};
use quadnav::control::ControllerKind;
use quadnav::experiment::{prepare, Prepared};
use quadnav::output::{to_json, write_comparison};
use quadnav::planning::rrt_connect;
use quadnav::scene::{self, Scene};
use quadnav::sim::{Flight, Summary};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "quadnav",
    version,
    about = "Safe navigation of quadrotor UAVs among obstacles: RRT-Connect + impedance control with virtual repulsive forces",
    long_about = "Safe navigation of quadrotor UAVs among obstacles.\n\nWith no command, runs `compare` on the three built-in scenes (office, outdoor, moving) with the thesis's controllers and writes everything under ./quadnav-out/."
)]
struct Cli {
    /// Print nothing but errors.
    #[arg(long, short, global = true)]
    quiet: bool,
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(clap::Args, Clone)]
struct SceneArgs {
    /// A built-in scene name (office, outdoor, moving) or the path of a scene file.
    scene: String,
    /// Override a scene field, e.g. `--set control.vrf.k_r=4 --set planner.margin=0.35`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Planner seed (same as `--set planner.seed=S`).
    #[arg(long)]
    seed: Option<u64>,
}

#[derive(Subcommand)]
enum Command {
    /// Fly one controller on a scene.
    Run {
        #[command(flatten)]
        scene: SceneArgs,
        /// Controller: pd, se3, imp, srf or vrf.
        #[arg(long, short)]
        controller: String,
        /// Output folder.
        #[arg(long, default_value = "quadnav-out")]
        out: PathBuf,
    },
    /// Fly several controllers on the same reference and compare them.
    Compare {
        #[command(flatten)]
        scene: SceneArgs,
        /// Comma-separated controllers (default: the scene's set, the thesis's for built-ins).
        #[arg(long, value_delimiter = ',')]
        controllers: Option<Vec<String>>,
        /// Output folder.
        #[arg(long, default_value = "quadnav-out")]
        out: PathBuf,
    },
    /// Plan the scene's reference with RRT-Connect, one or more trials.
    Plan {
        #[command(flatten)]
        scene: SceneArgs,
        /// Number of trials, with seeds S, S+1, …
        #[arg(long, default_value_t = 1)]
        trials: u64,
        /// Print one JSON object per trial (keys seed, success, time_s, length_m, vertices).
        #[arg(long)]
        json: bool,
    },
    /// List the built-in scenes.
    Scenes,
    /// Scene files.
    Scene {
        #[command(subcommand)]
        action: SceneAction,
    },
}

#[derive(Subcommand)]
enum SceneAction {
    /// Print a built-in scene as a template to copy.
    Show {
        /// Built-in scene name.
        name: String,
    },
}

fn load(args: &SceneArgs) -> Result<Scene, String> {
    let mut sets = args.set.clone();
    if let Some(s) = args.seed {
        sets.push(format!("planner.seed={s}"));
    }
    scene::load(&args.scene, &sets).map_err(|e| e.to_string())
}

fn parse_controllers(names: &[String]) -> Result<Vec<ControllerKind>, String> {
    names
        .iter()
        .map(|n| {
            n.parse::<ControllerKind>()
                .map_err(|e| format!("--controllers: {e}"))
        })
        .collect()
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let quiet = cli.quiet;
    let result = match cli.command {
        None => default_run(quiet),
        Some(Command::Run {
            scene,
            controller,
            out,
        }) => (|| {
            let kind: ControllerKind = controller
                .parse()
                .map_err(|e| format!("--controller: {e}"))?;
            compare(&scene, vec![kind], &out, quiet).map(|_| ())
        })(),
        Some(Command::Compare {
            scene,
            controllers,
            out,
        }) => (|| {
            let kinds = match controllers {
                Some(c) => parse_controllers(&c)?,
                None => Vec::new(),
            };
            compare(&scene, kinds, &out, quiet).map(|_| ())
        })(),
        Some(Command::Plan {
            scene,
            trials,
            json,
        }) => plan(&scene, trials, json, quiet),
        Some(Command::Scenes) => {
            for (name, text) in scene::BUILTIN {
                let desc = text
                    .lines()
                    .find_map(|l| l.strip_prefix("description = "))
                    .unwrap_or("")
                    .trim_matches('"');
                println!("{name:<8} {desc}");
            }
            Ok(())
        }
        Some(Command::Scene {
            action: SceneAction::Show { name },
        }) => match scene::builtin_text(&name) {
            Some(t) => {
                print!("{t}");
                Ok(())
            }
            None => Err(format!(
                "`{name}` is not a built-in scene (built-ins: office, outdoor, moving)"
            )),
        },
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

fn default_run(quiet: bool) -> Result<(), String> {
    let out = PathBuf::from("quadnav-out");
    for (name, _) in scene::BUILTIN {
        let args = SceneArgs {
            scene: name.to_string(),
            set: Vec::new(),
            seed: None,
        };
        compare(&args, Vec::new(), &out, quiet)?;
    }
    if !quiet {
        println!("outputs written under {}", out.display());
    }
    Ok(())
}

fn compare(
    args: &SceneArgs,
    kinds: Vec<ControllerKind>,
    out: &std::path::Path,
    quiet: bool,
) -> Result<(Prepared, Vec<Flight>), String> {
    let scene = load(args)?;
    let kinds = if kinds.is_empty() {
        scene.controllers.clone()
    } else {
        kinds
    };
    let prepared = prepare(scene).map_err(|e| e.to_string())?;
    let flights: Vec<Flight> = kinds.iter().map(|k| prepared.fly(*k)).collect();
    let dir = write_comparison(out, &prepared, &flights).map_err(|e| e.to_string())?;
    if !quiet {
        print_table(&prepared, &flights);
        println!("  written to {}", dir.display());
    }
    Ok((prepared, flights))
}

fn fmt_opt(v: Option<f64>) -> String {
    v.map_or("-".into(), |x| format!("{x:.1}"))
}

fn print_table(p: &Prepared, flights: &[Flight]) {
    let s = &p.scene;
    println!();
    println!(
        "scene {} — {} (seed {}, path {:.2} m, {} waypoints, t_d {:.1} s, D_s {:.3} m, §5.5 conditions {})",
        s.name,
        s.description,
        p.plan.seed,
        p.plan.length_m,
        p.plan.path.len(),
        p.reference.duration(),
        p.d_s,
        if p.safety.all_hold { "hold" } else { "do not all hold" }
    );
    println!(
        "  {:<5} {:<24} {:>8} {:>9} {:>8} {:>10} {:>8} {:>8} {:>8} {:>8} {:>9} {:>7}",
        "ctrl",
        "outcome",
        "contacts",
        "contact_s",
        "ground",
        "min_eta_m",
        "rms_m",
        "max_m",
        "peak_fr",
        "peak_T",
        "effort",
        "goal_s"
    );
    for f in flights {
        let m: &Summary = &f.summary;
        println!(
            "  {:<5} {:<24} {:>8} {:>9.2} {:>8} {:>10.3} {:>8.3} {:>8.3} {:>8.2} {:>8.2} {:>9.2} {:>7}",
            m.controller,
            m.outcome.name(),
            m.contacts,
            m.contact_time_s,
            m.ground_contacts,
            m.min_eta_min_m,
            m.rms_tracking_error_m,
            m.max_tracking_error_m,
            m.peak_repulsive_force_n,
            m.peak_thrust_n,
            m.control_effort,
            fmt_opt(m.time_to_goal_s)
        );
    }
}

#[derive(serde::Serialize)]
struct Trial {
    seed: u64,
    success: bool,
    time_s: f64,
    length_m: Option<f64>,
    vertices: Option<usize>,
    iterations: Option<usize>,
    error: Option<String>,
}

fn plan(args: &SceneArgs, trials: u64, json: bool, quiet: bool) -> Result<(), String> {
    if trials == 0 {
        return Err("--trials: must be at least 1".into());
    }
    let scene = load(args)?;
    let base = scene.planner.seed;
    for k in 0..trials {
        let mut cfg = scene.planner.clone();
        cfg.seed = base.wrapping_add(k);
        let t0 = std::time::Instant::now();
        let res = rrt_connect(
            &scene.world.known(),
            &scene.bounds,
            scene.start,
            scene.goal,
            &cfg,
        );
        let elapsed = t0.elapsed().as_secs_f64();
        let trial = match &res {
            Ok(p) => Trial {
                seed: cfg.seed,
                success: true,
                time_s: p.time_s,
                length_m: Some(p.length_m),
                vertices: Some(p.vertices),
                iterations: Some(p.iterations),
                error: None,
            },
            Err(e) => Trial {
                seed: cfg.seed,
                success: false,
                time_s: elapsed,
                length_m: None,
                vertices: None,
                iterations: None,
                error: Some(e.to_string()),
            },
        };
        if json {
            println!("{}", serde_json::to_string(&trial).unwrap_or_default());
        } else if !quiet {
            match &res {
                Ok(p) => {
                    println!(
                        "seed {}: path {:.2} m, {} waypoints ({} raw), {} vertices, {} iterations, {:.2} ms",
                        cfg.seed,
                        p.length_m,
                        p.path.len(),
                        p.raw_path.len(),
                        p.vertices,
                        p.iterations,
                        p.time_s * 1e3
                    );
                    if trials == 1 {
                        for (i, w) in p.path.iter().enumerate() {
                            println!("  {i:>3}: [{:.3}, {:.3}, {:.3}]", w.x, w.y, w.z);
                        }
                    }
                }
                Err(e) => println!("seed {}: failed: {e}", cfg.seed),
            }
        }
    }
    let _ = to_json::<()>;
    Ok(())
}
