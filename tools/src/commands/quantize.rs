//! `snake quantize`: float actor weights (safetensors) -> policy blob, with a report.

use std::path::PathBuf;

use snake_policy::{Layout, MAX_WEIGHTS};

use crate::quantize::actor::FloatActor;
use crate::quantize::quantizer::{QuantLayer, action_error, quantize};
use crate::quantize::random_observations;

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
    /// Number of modules N (observation 6N-3, actions N-1).
    #[arg(long, value_parser = clap::value_parser!(u8).range(2..=16))]
    modules: u8,
    /// Where to write the blob.
    #[arg(long)]
    out: PathBuf,
    /// Random in-range observations to calibrate the activation scales on.
    #[arg(long, default_value_t = 1000)]
    calibration: usize,
    /// Random in-range observations to measure the action error on.
    #[arg(long, default_value_t = 10_000)]
    observations: usize,
    /// Seed of the calibration and evaluation observations.
    #[arg(long, default_value_t = 2)]
    seed: u64,
    /// Also write the float actor's weights here (safetensors): a random actor can then be quantized
    /// again through `--weights`.
    #[arg(long)]
    save_float: Option<PathBuf>,
    /// Refuse the result (exit 1, no blob) if the largest action error reaches this.
    #[arg(long, default_value_t = 0.02)]
    max_error: f64,
}

pub fn exec(args: &Args) -> Result<(), String> {
    let layout = Layout::new(args.modules).map_err(|_| "modules out of range".to_string())?;
    let actor = match (&args.weights, args.random_init) {
        (Some(path), _) => {
            let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
            FloatActor::from_safetensors(&bytes, layout)?
        }
        (None, Some(seed)) => match args.hidden[..] {
            [h1, h2] => FloatActor::random(layout, [h1, h2], seed),
            _ => return Err("--hidden takes two widths".into()),
        },
        (None, None) => return Err("give --weights or --random-init".into()),
    };
    if let Some(path) = &args.save_float {
        std::fs::write(path, actor.to_safetensors()?).map_err(|e| format!("{}: {e}", path.display()))?;
    }
    let q = quantize(&actor, &random_observations(layout, args.calibration, args.seed))?;
    println!(
        "layer  in  out  input scale   weight scale (min..max)   output scale   shift (min..max)  clamped biases"
    );
    for (l, layer) in q.layers.iter().enumerate() {
        print_layer(l, layer);
    }
    let mut store = vec![0; MAX_WEIGHTS];
    let policy = q.policy(&mut store)?;
    let blob = q.blob()?;
    let observations = random_observations(layout, args.observations, args.seed + 1);
    let e = action_error(&actor, &policy, &observations)?;
    println!(
        "action error, float vs quantized, {} observations ({} actions): mean {:.6}, max {:.6}",
        args.observations, e.actions, e.mean, e.max
    );
    println!("blob: {} bytes, {} multiply-accumulates per inference", blob.len(), policy.macs());
    if e.max >= args.max_error {
        return Err(format!("largest action error {:.6} reaches --max-error {}", e.max, args.max_error));
    }
    std::fs::write(&args.out, &blob).map_err(|e| format!("{}: {e}", args.out.display()))?;
    println!("wrote {}", args.out.display());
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
