//! Training corpora: seeded random specifications from the template families, written as
//! derivations of a domain grammar with their propositions placed on random slots.

use clarify_logic::Spec;
use clarify_logic::grammar::{Grammar, GrammarError, Logic, Vocabulary};
use clarify_logic::templates::{self, Family, TemplateConfig};
use rand::SeedableRng;
use rand::seq::SliceRandom;
use serde::{Deserialize, Serialize};

/// The three grammar fragments a model is trained for (school and factory share `Sites`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum VaeDomain {
    /// STL on the Panda tabletop.
    Panda,
    /// STL on the Go2 sites (school, factory).
    Sites,
    /// LTL on the City landmark graph.
    City,
}

impl VaeDomain {
    /// Every fragment.
    pub const ALL: [VaeDomain; 3] = [VaeDomain::Panda, VaeDomain::Sites, VaeDomain::City];

    /// The fragment of a domain name (`panda`, `school`, `factory`, `sites`, `city`, `city:MAP`).
    pub fn from_domain(name: &str) -> Option<Self> {
        let name = name.trim().to_ascii_lowercase();
        match name.split(':').next().unwrap_or("") {
            "panda" => Some(VaeDomain::Panda),
            "school" | "factory" | "sites" => Some(VaeDomain::Sites),
            "city" => Some(VaeDomain::City),
            _ => None,
        }
    }

    /// Its name, as in checkpoint metadata and `models/` file names.
    pub fn name(self) -> &'static str {
        match self {
            VaeDomain::Panda => "panda",
            VaeDomain::Sites => "sites",
            VaeDomain::City => "city",
        }
    }

    /// The fragment's grammar.
    pub fn grammar(self) -> Grammar {
        match self {
            VaeDomain::Panda => Grammar::stl_panda(),
            VaeDomain::Sites => Grammar::stl_sites(),
            VaeDomain::City => Grammar::ltl_city(),
        }
    }

    /// The template sampler settings the corpus is drawn with.
    pub fn templates(self) -> TemplateConfig {
        match self {
            VaeDomain::Panda => TemplateConfig::panda(),
            VaeDomain::Sites => TemplateConfig::planar(64, 1.0),
            VaeDomain::City => TemplateConfig::city(),
        }
    }

    /// Longest derivation the models read and write (above the corpus's 99.9th percentile).
    pub fn max_len(self) -> usize {
        match self {
            VaeDomain::Panda | VaeDomain::Sites => 96,
            VaeDomain::City => 64,
        }
    }
}

/// Draws one abstract template specification of the training mix (TeLoGraF 1:3:2:4).
pub fn sample_spec(domain: VaeDomain, rng: &mut impl rand::Rng) -> Result<Spec, String> {
    let family = Family::sample_training_mix(rng);
    let config = domain.templates();
    match domain.grammar().logic() {
        Logic::Stl => templates::sample_stl(family, &config, rng).map(Spec::Stl),
        Logic::Ltl => templates::sample_ltl(family, &config, rng).map(Spec::Ltl),
    }
    .map_err(|e| e.to_string())
}

/// The proposition keys of a specification, in first-occurrence order.
pub fn proposition_keys(spec: &Spec) -> Vec<String> {
    match spec {
        Spec::Stl(f) => f.props().iter().map(|p| p.key()).collect(),
        Spec::Ltl(f) => f.props(),
    }
}

/// A vocabulary of the grammar's full slot count with `keys` on distinct random slots and
/// filler propositions elsewhere, so the model sees every slot.
pub fn random_vocabulary(
    grammar: &Grammar,
    keys: &[String],
    rng: &mut impl rand::Rng,
) -> Result<Vocabulary, GrammarError> {
    let slots = grammar.spec().slots;
    let mut names: Vec<String> = (0..slots)
        .map(|k| match grammar.logic() {
            Logic::Stl => format!("filler(f{k})"),
            Logic::Ltl => format!("filler_{k}"),
        })
        .collect();
    let mut positions: Vec<usize> = (0..slots).collect();
    positions.shuffle(rng);
    for (key, &pos) in keys.iter().zip(&positions) {
        names[pos] = key.clone();
    }
    Vocabulary::new(grammar.logic(), &names)
}

/// `n` seeded derivations for `domain`; formulas longer than its `max_len` are redrawn.
pub fn derivations(domain: VaeDomain, n: usize, seed: u64) -> Result<Vec<Vec<usize>>, String> {
    let grammar = domain.grammar();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut out = Vec::with_capacity(n);
    let mut rejected = 0usize;
    while out.len() < n {
        let spec = sample_spec(domain, &mut rng)?;
        let vocab = random_vocabulary(&grammar, &proposition_keys(&spec), &mut rng)
            .map_err(|e| e.to_string())?;
        let tokens = grammar.encode(&spec, &vocab).map_err(|e| e.to_string())?;
        if tokens.len() <= domain.max_len() {
            out.push(tokens);
        } else {
            rejected += 1;
            if rejected > n + 1000 {
                return Err(format!(
                    "more than {rejected} template formulas exceed max_len {}",
                    domain.max_len()
                ));
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_domain_corpus_round_trips_through_its_grammar() {
        for domain in VaeDomain::ALL {
            let grammar = domain.grammar();
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
            let mut lens = Vec::new();
            for _ in 0..300 {
                let spec = sample_spec(domain, &mut rng).unwrap();
                let vocab =
                    random_vocabulary(&grammar, &proposition_keys(&spec), &mut rng).unwrap();
                let tokens = grammar.encode(&spec, &vocab).unwrap();
                assert_eq!(grammar.decode(&tokens, &vocab).unwrap(), spec);
                lens.push(tokens.len());
            }
            lens.sort_unstable();
            eprintln!(
                "{}: median {} p99 {} max {}",
                domain.name(),
                lens[lens.len() / 2],
                lens[lens.len() * 99 / 100],
                lens[lens.len() - 1]
            );
        }
    }
}
