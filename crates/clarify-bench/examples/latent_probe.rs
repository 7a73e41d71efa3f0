//! Diagnostic: how the shipped VAE treats one formula in one scene — its reconstruction from
//! the latent mean and what samples around it decode to (`cargo run --release -p
//! clarify-bench --example latent_probe -- SCENE FORMULA [RADIUS] [N]`; `CLARIFY_VAE=FILE`
//! probes another checkpoint).

use clarify_bal::LatentCodec;
use clarify_bench::pipeline::scene_codec;
use clarify_logic::Spec;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let (Some(scene), Some(formula)) = (args.get(1), args.get(2)) else {
        anyhow::bail!("usage: latent_probe SCENE FORMULA [RADIUS] [N]");
    };
    let radius: f64 = args.get(3).map_or(Ok(0.5), |s| s.parse())?;
    let n: usize = args.get(4).map_or(Ok(12), |s| s.parse())?;
    let scene = clarify_scene::load(scene)?;
    // CLARIFY_VAE=FILE probes a checkpoint other than the shipped one.
    let codec = match std::env::var_os("CLARIFY_VAE") {
        Some(path) => {
            let domain = clarify_bench::pipeline::vae_domain(scene.domain);
            let vae = clarify_vae::Vae::load(std::path::Path::new(&path), domain.grammar())?;
            clarify_bench::pipeline::codec_with(&scene, std::sync::Arc::new(vae))?
        }
        None => scene_codec(&scene)?,
    };
    let spec = match scene.domain {
        clarify_scene::Domain::City => Spec::Ltl(clarify_logic::ltl::parse(formula)?),
        _ => Spec::Stl(clarify_logic::stl::parse(formula)?),
    };
    let z = codec
        .encode(std::slice::from_ref(&spec))
        .map_err(|e| anyhow::anyhow!("{e}"))?
        .remove(0);
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let mut points = vec![z.clone()];
    for _ in 0..n {
        points.push(
            z.iter()
                .map(|c| c + radius * rng.sample::<f64, _>(StandardNormal))
                .collect(),
        );
    }
    let decoded = codec.decode(&points).map_err(|e| anyhow::anyhow!("{e}"))?;
    for (i, d) in decoded.iter().enumerate() {
        let label = if i == 0 { "mean" } else { "sample" };
        match d {
            Some(s) => println!("{label}: {}", clarify_bal::canonical_formula(s)),
            None => println!("{label}: (no grounded formula)"),
        }
    }
    Ok(())
}
