//! The public codec API the Bayesian loop builds on: binding a scene's propositions, encoding
//! grounded specifications, decoding and sampling latent points, and the shipped models.

use std::sync::Arc;

use clarify_logic::Spec;
use clarify_logic::stl::Formula;
use clarify_vae::{ModelConfig, SceneCodec, Vae, VaeDomain, VaeError, pipeline};

fn panda_propositions() -> Vec<String> {
    (0..6)
        .flat_map(|i| [format!("reach(cube_{i})"), format!("avoid(cube_{i})")])
        .collect()
}

#[test]
fn a_scene_codec_encodes_grounded_specs_and_decodes_only_to_scene_propositions() {
    let vae = Arc::new(Vae::new(
        ModelConfig::tiny(40),
        VaeDomain::Panda.grammar(),
        2,
    ));
    let codec = SceneCodec::new(vae, &panda_propositions()).unwrap();
    let spec = Spec::Stl(Formula::And(vec![
        Formula::eventually(1.6, 3.15, Formula::prop("reach", "cube_3")),
        Formula::always(0.0, 3.15, Formula::prop("avoid", "cube_1")),
    ]));
    let z = codec.encode(std::slice::from_ref(&spec)).unwrap();
    assert_eq!(z[0].len(), 16);
    let again = codec.encode(&[spec]).unwrap();
    assert_eq!(z, again, "encoding is deterministic");
    let samples = codec.sample_prior(64, 3).unwrap();
    let near = codec.sample_near(&z, 4).unwrap();
    let props = panda_propositions();
    for spec in samples.iter().map(|(_, s)| s).chain(&near) {
        let Some(Spec::Stl(f)) = spec else {
            panic!("undecodable sample {spec:?}")
        };
        for p in f.props() {
            assert!(
                props.contains(&p.key()),
                "{} is not a scene proposition",
                p.key()
            );
        }
    }
}

#[test]
fn unknown_propositions_and_wrong_dimensions_are_reported() {
    let vae = Arc::new(Vae::new(
        ModelConfig::tiny(40),
        VaeDomain::Panda.grammar(),
        2,
    ));
    let codec = SceneCodec::new(vae, &panda_propositions()).unwrap();
    let unknown = Spec::Stl(Formula::prop("reach", "ghost"));
    assert!(matches!(
        codec.encode(&[unknown]),
        Err(VaeError::Grammar { index: 0, .. })
    ));
    assert!(matches!(
        codec.decode(&[vec![0.0; 3]]),
        Err(VaeError::Dimension { .. })
    ));
}

#[test]
fn shipped_models_load_for_every_fragment_and_reconstruct_held_out_formulas() {
    for domain in VaeDomain::ALL {
        let vae = Vae::builtin(domain).unwrap();
        assert_eq!(vae.grammar().hash(), domain.grammar().hash());
        let held = pipeline::heldout(domain, 100, 1).unwrap();
        let report = clarify_vae::eval::evaluate(&vae, &held, 100, 1);
        assert_eq!(report.validity, 1.0, "{}", domain.name());
        assert!(report.token_exact > 0.25, "{}: {report:?}", domain.name());
    }
}
