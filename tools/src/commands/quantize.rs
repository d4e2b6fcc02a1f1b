//! `snake quantize`: float actor weights (safetensors) -> policy blob, with a report.

use std::path::PathBuf;

use crate::keys::SignArgs;
use crate::quantize::actor::{FloatActor, Input};
use crate::quantize::quantizer::{MAX_ACTION_ERROR, QuantLayer, quantize_checked};
use crate::quantize::random_observations;
use crate::train::{Task, rollout_observations};

#[derive(Debug, clap::Args)]
#[command(group = clap::ArgGroup::new("source").required(true))]
pub struct Args {
    /// Float weights: l1..l3 `.weight`/`.bias` tensors, f32, PyTorch layout (docs/policy.md).
    #[arg(long, group = "source")]
    weights: Option<PathBuf>,
    /// Instead of weights, a randomly initialised actor from this seed (PyTorch's default init).
    #[arg(long, group = "source")]
    random_init: Option<u64>,
    /// Hidden widths of the random actor.
    #[arg(long, value_delimiter = ',', default_values_t = [64usize, 64])]
    hidden: Vec<usize>,
    /// The robot (N: observation 6N-3, actions N-1) and, with `--rollouts`, the task it runs.
    #[command(flatten)]
    task: Task,
    /// A modular (shared) actor runs on any length: calibrate and measure it on each of these
    /// (default: --modules alone).
    #[arg(long, value_delimiter = ',', value_parser = clap::value_parser!(u8))]
    mix: Vec<u8>,
    /// Calibrate on the observations of the float actor on the task in this many episodes from rest
    /// and as many from randomised states, and measure the error on as many others (what `snake
    /// train` does), instead of on random in-range observations (0).
    #[arg(long, default_value_t = 0)]
    rollouts: u64,
    /// Where to write the blob.
    #[arg(long)]
    out: PathBuf,
    /// Random in-range observations to calibrate the activation scales on (without `--rollouts`).
    #[arg(long, default_value_t = 1000)]
    calibration: usize,
    /// Random in-range observations to measure the action error on (without `--rollouts`).
    #[arg(long, default_value_t = 10_000)]
    observations: usize,
    /// Seed of the random calibration and evaluation observations (`--rollouts` takes the episodes
    /// of seeds 0..2K, as `snake train`'s export does).
    #[arg(long, default_value_t = 2)]
    seed: u64,
    /// Also write the float actor's weights here (safetensors): a random actor can then be quantized
    /// again through `--weights`.
    #[arg(long)]
    save_float: Option<PathBuf>,
    /// Refuse the result (exit 1, no blob) if the largest action error reaches this.
    #[arg(long, default_value_t = MAX_ACTION_ERROR)]
    max_error: f64,
    #[command(flatten)]
    key: SignArgs,
}

pub fn exec(args: &Args) -> Result<(), crate::error::Error> {
    let signer = args.key.signer()?;
    let layout = args.task.layout()?;
    let actor = match (&args.weights, args.random_init) {
        (Some(path), _) => {
            let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
            FloatActor::from_safetensors(&bytes, layout)?
        }
        (None, Some(seed)) => match args.hidden[..] {
            [h1, h2] => FloatActor::random(Input::Dense(layout), [h1, h2], seed),
            _ => return Err("--hidden takes two widths".into()),
        },
        (None, None) => return Err("give --weights or --random-init".into()),
    };
    if let Some(path) = &args.save_float {
        std::fs::write(path, actor.to_safetensors()?).map_err(|e| format!("{}: {e}", path.display()))?;
    }
    let tasks: Vec<Task> = match args.mix.as_slice() {
        [] => vec![args.task.clone()],
        mix => args.task.mix(mix),
    };
    let (mut calibration, mut evaluation) = (Vec::new(), Vec::new());
    for task in &tasks {
        if args.rollouts > 0 {
            let k = args.rollouts;
            calibration.push(rollout_observations(&actor, task, 0..k)?);
            evaluation.push(rollout_observations(&actor, task, k..2 * k)?);
        } else {
            let layout = task.layout()?;
            calibration.push(random_observations(layout, args.calibration, args.seed));
            evaluation.push(random_observations(layout, args.observations, args.seed + 1));
        }
    }
    let lengths: Vec<u8> = tasks.iter().map(|t| t.modules).collect();
    let source = match args.rollouts {
        0 => format!("random observations on {lengths:?} modules"),
        k => format!("rollout observations of {} episodes on {lengths:?} modules", 2 * k),
    };
    let q = quantize_checked(&actor, &calibration, &evaluation, args.max_error)?;
    println!(
        "layer  in  out  input scale   weight scale (min..max)   output scale   shift (min..max)  clamped biases"
    );
    for (l, layer) in q.quantized.layers.iter().enumerate() {
        print_layer(l, layer);
    }
    println!(
        "action error, float vs quantized, {} {source} ({} actions): mean {:.6}, max {:.6}",
        evaluation.iter().map(|set| set.values.len()).sum::<usize>(),
        q.error.actions,
        q.error.mean,
        q.error.max
    );
    let macs: Vec<String> = q.macs.iter().map(|(n, macs)| format!("{macs} on {n} modules")).collect();
    println!("blob: {} bytes; multiply-accumulates per inference: {}", q.blob.len(), macs.join(", "));
    std::fs::write(&args.out, signer.sign(&q.blob)).map_err(|e| format!("{}: {e}", args.out.display()))?;
    println!("wrote {}, signed with {}", args.out.display(), signer.name);
    Ok(())
}

fn print_layer(l: usize, q: &QuantLayer) {
    let (wmin, wmax) = q.weight_scales.iter().fold((f64::MAX, 0f64), |(a, b), &s| (a.min(s), b.max(s)));
    let (smin, smax) = q.scale.iter().fold((i8::MAX, i8::MIN), |(a, b), s| (a.min(s.shift), b.max(s.shift)));
    println!(
        "{:>5} {:>3} {:>4}  {:>11.4e}   {:>10.4e}..{:<10.4e}   {:>11.4e}   {:>6}..{:<6}    {}",
        l + 1,
        q.inputs,
        q.outputs,
        q.input_scale,
        wmin,
        wmax,
        q.output_scale,
        smin,
        smax,
        q.clamped_biases
    );
}
