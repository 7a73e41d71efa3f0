//! Evaluation of a trained model: validity of decoded prior samples, held-out reconstruction,
//! and how well latent distance tracks formula similarity (tree-edit distance).

use clarify_logic::Spec;
use clarify_logic::grammar::{Grammar, Rule, Vocabulary};
use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};

use crate::codec::Vae;
use crate::encoder::{Batch, encoder_forward};
use crate::model::Tables;
use crate::objective::kl_term;
use crate::refine::{RefineSettings, refine_latents};
use crate::train::{greedy_reconstructions, reconstruction_of};

/// What `clarify vae eval` reports.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EvalReport {
    /// Prior samples decoded and held-out formulas reconstructed.
    pub n: usize,
    /// Share of decoded prior samples that build, print and parse back to themselves.
    pub validity: f64,
    /// Held-out token-exact reconstruction (mean per-position agreement).
    pub token_exact: f64,
    /// Held-out share of formulas reconstructed exactly.
    pub formula_exact: f64,
    /// Spearman correlation of latent distance ‖μ_a − μ_b‖ with tree-edit distance over pairs.
    pub ted_spearman: f64,
    /// Pairs used for the correlation.
    pub pairs: usize,
    /// Where inexact reconstructions first go wrong (tells bound errors from slot or
    /// structure errors).
    pub first_error: FirstErrors,
    /// Held-out token-exact reconstruction when each latent point is first refined for the
    /// decoder ([`crate::refine`], default settings): what the decoder reproduces from the best
    /// point found near μ, so the gap to [`EvalReport::token_exact`] is what a better encoder
    /// could add and the gap above it is at least partly the decoder's.
    pub refined_token_exact: f64,
    /// Held-out KL(q(z|x) ‖ N(0, I)) per latent dimension in nats: how much each dimension
    /// carries, so a dimension pinned at the free-bits floor (capacity-bound) or near zero
    /// (collapsed) shows.
    pub kl_per_dim: Vec<f64>,
}

/// Whether a specification survives printing and parsing unchanged (the "parses" test).
pub fn reparses(spec: &Spec) -> bool {
    match spec {
        Spec::Stl(f) => clarify_logic::stl::parse(&f.to_string()).is_ok_and(|g| &g == f),
        Spec::Ltl(f) => clarify_logic::ltl::parse(&f.to_string()).is_ok_and(|g| &g == f),
    }
}

/// Evaluates `vae` on `heldout` derivations and `n` prior samples, seeded.
pub fn evaluate(vae: &Vae, heldout: &[Vec<usize>], n: usize, seed: u64) -> EvalReport {
    let grammar = vae.grammar();
    let vocab = Vocabulary::synthetic(grammar.logic(), grammar.spec().slots);
    let points = vae.prior_points(n, seed);
    let decoded = vae.decode_tokens(&points, vocab.len()).unwrap_or_default();
    let valid = decoded
        .iter()
        .filter(|t| grammar.decode(t, &vocab).is_ok_and(|s| reparses(&s)))
        .count();
    let held = &heldout[..heldout.len().min(n)];
    let decoded = greedy_reconstructions(vae, held);
    let rec = reconstruction_of(held, &decoded);
    let first_error = first_errors(grammar, held, &decoded);
    let (ted_spearman, pairs) = latent_ted_correlation(vae, held, 2000, seed);
    let kl_per_dim = kl_per_dimension(vae, held);
    let refined = refined_reconstructions(vae, held, RefineSettings::default());
    let refined_token_exact = reconstruction_of(held, &refined).token_exact;
    EvalReport {
        n,
        validity: valid as f64 / n.max(1) as f64,
        token_exact: rec.token_exact,
        formula_exact: rec.formula_exact,
        ted_spearman,
        pairs,
        first_error,
        refined_token_exact,
        kl_per_dim,
    }
}

/// Greedy reconstructions of `seqs` from latent points refined for the decoder.
pub fn refined_reconstructions(
    vae: &Vae,
    seqs: &[Vec<usize>],
    settings: RefineSettings,
) -> Vec<Vec<usize>> {
    let tables = Tables::new(vae.grammar());
    let mu = vae.encode_tokens(seqs);
    // One half per core, refined 32 derivations at a time.
    let half = seqs.len().div_ceil(2).max(1);
    let halves: Vec<std::ops::Range<usize>> = (0..seqs.len())
        .step_by(half)
        .map(|a| a..(a + half).min(seqs.len()))
        .collect();
    let points: Vec<Vec<f64>> = crate::objective::run_parallel(&halves, |r| {
        let mut out = Vec::with_capacity(r.len());
        for (s, m) in seqs[r.clone()].chunks(32).zip(mu[r.clone()].chunks(32)) {
            let refs: Vec<&[usize]> = s.iter().map(Vec::as_slice).collect();
            let mut z: Vec<f32> = m.iter().flatten().map(|&x| x as f32).collect();
            refine_latents(vae.weights(), &tables, &refs, &mut z, settings);
            out.extend(
                z.chunks_exact(vae.dim())
                    .map(|r| r.iter().map(|&x| f64::from(x)).collect::<Vec<f64>>()),
            );
        }
        out
    })
    .into_iter()
    .flatten()
    .collect();
    vae.decode_tokens(&points, vae.grammar().spec().slots)
        .unwrap_or_default()
}

/// The mean KL of the posterior from the prior per latent dimension over `seqs`, in nats.
pub fn kl_per_dimension(vae: &Vae, seqs: &[Vec<usize>]) -> Vec<f64> {
    let d = vae.dim();
    let mut kl = vec![0.0_f64; d];
    let tables = Tables::new(vae.grammar());
    for chunk in seqs.chunks(64) {
        let refs: Vec<&[usize]> = chunk.iter().map(Vec::as_slice).collect();
        let batch = Batch::new(&refs, tables.pad);
        let (posterior, _) = encoder_forward(vae.weights(), &batch);
        for (i, (&m, &l)) in posterior.mu.iter().zip(&posterior.logvar).enumerate() {
            kl[i % d] += f64::from(kl_term(m, l));
        }
    }
    kl.iter_mut().for_each(|k| *k /= seqs.len().max(1) as f64);
    kl
}

/// Where greedy reconstructions first depart from the original.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct FirstErrors {
    /// For each non-terminal, the share of formulas whose first wrong production rewrites it,
    /// largest first.
    pub by_nonterminal: Vec<(String, f64)>,
    /// Where that first error is an interval bound (`Lo` or `Len`), the mean distance in time
    /// steps between the decoded and the original value: 1 means off by one step of dt.
    pub bound_offset_steps: Option<f64>,
}

/// Measures [`FirstErrors`] of the reconstructions `decoded` of `seqs`.
pub fn first_errors(grammar: &Grammar, seqs: &[Vec<usize>], decoded: &[Vec<usize>]) -> FirstErrors {
    if seqs.is_empty() {
        return FirstErrors::default();
    }
    let bound = |t: usize| match grammar.productions().get(t).map(|p| p.rule) {
        Some(Rule::Lo(k) | Rule::Len(k)) => Some(k as f64),
        _ => None,
    };
    let mut counts = std::collections::BTreeMap::<&'static str, usize>::new();
    let (mut offset, mut bounds) = (0.0, 0usize);
    for (want, got) in seqs.iter().zip(decoded) {
        let at = want.iter().zip(got).position(|(a, b)| a != b);
        let token = match at {
            Some(i) => {
                if let (Some(a), Some(b)) = (bound(want[i]), bound(got[i])) {
                    offset += (a - b).abs();
                    bounds += 1;
                }
                Some(want[i])
            }
            // One is a prefix of the other: the shorter one ended (or padded) early.
            None if want.len() != got.len() => want.get(got.len()).or(got.get(want.len())).copied(),
            None => None,
        };
        if let Some(p) = token.and_then(|t| grammar.productions().get(t)) {
            *counts.entry(p.lhs.name()).or_default() += 1;
        }
    }
    let mut by_nonterminal: Vec<(String, f64)> = counts
        .into_iter()
        .map(|(k, c)| (k.to_string(), c as f64 / seqs.len() as f64))
        .collect();
    by_nonterminal.sort_by(|a, b| b.1.total_cmp(&a.1));
    FirstErrors {
        by_nonterminal,
        bound_offset_steps: (bounds > 0).then(|| offset / bounds as f64),
    }
}

/// Spearman correlation between latent and tree-edit distances over random pairs.
pub fn latent_ted_correlation(
    vae: &Vae,
    seqs: &[Vec<usize>],
    pairs: usize,
    seed: u64,
) -> (f64, usize) {
    if seqs.len() < 2 {
        return (0.0, 0);
    }
    let mu = vae.encode_tokens(seqs);
    let trees: Vec<PostOrder> = seqs
        .iter()
        .map(|s| PostOrder::new(vae.grammar(), s))
        .collect();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ 0x7ed);
    let (mut lat, mut ted) = (Vec::with_capacity(pairs), Vec::with_capacity(pairs));
    for _ in 0..pairs {
        let a = rng.gen_range(0..seqs.len());
        let b = rng.gen_range(0..seqs.len());
        if a == b {
            continue;
        }
        let d: f64 = mu[a]
            .iter()
            .zip(&mu[b])
            .map(|(x, y)| (x - y) * (x - y))
            .sum::<f64>()
            .sqrt();
        lat.push(d);
        ted.push(tree_edit_distance(&trees[a], &trees[b]) as f64);
    }
    (spearman(&lat, &ted), lat.len())
}

fn ranks(x: &[f64]) -> Vec<f64> {
    let mut idx: Vec<usize> = (0..x.len()).collect();
    idx.sort_by(|&a, &b| x[a].total_cmp(&x[b]));
    let mut r = vec![0.0; x.len()];
    let mut i = 0;
    while i < idx.len() {
        let mut j = i;
        while j + 1 < idx.len() && x[idx[j + 1]] == x[idx[i]] {
            j += 1;
        }
        let avg = (i + j) as f64 / 2.0;
        for &k in &idx[i..=j] {
            r[k] = avg;
        }
        i = j + 1;
    }
    r
}

/// Spearman rank correlation (Pearson on average ranks); 0 when either side is constant.
pub fn spearman(x: &[f64], y: &[f64]) -> f64 {
    let (rx, ry) = (ranks(x), ranks(y));
    let n = rx.len() as f64;
    if n < 2.0 {
        return 0.0;
    }
    let (mx, my) = (rx.iter().sum::<f64>() / n, ry.iter().sum::<f64>() / n);
    let cov: f64 = rx.iter().zip(&ry).map(|(a, b)| (a - mx) * (b - my)).sum();
    let vx: f64 = rx.iter().map(|a| (a - mx) * (a - mx)).sum();
    let vy: f64 = ry.iter().map(|b| (b - my) * (b - my)).sum();
    if vx == 0.0 || vy == 0.0 {
        0.0
    } else {
        cov / (vx * vy).sqrt()
    }
}

/// A derivation tree in post-order: labels and leftmost-leaf descendants (Zhang–Shasha).
pub struct PostOrder {
    labels: Vec<usize>,
    lmd: Vec<usize>,
    keyroots: Vec<usize>,
}

impl PostOrder {
    /// The derivation tree of a token sequence (one node per production, children per RHS).
    pub fn new(grammar: &Grammar, tokens: &[usize]) -> Self {
        let mut labels = Vec::with_capacity(tokens.len());
        let mut lmd = Vec::with_capacity(tokens.len());
        let mut at = 0;
        walk(grammar, tokens, &mut at, &mut labels, &mut lmd);
        let mut keyroots: Vec<usize> = (0..labels.len())
            .filter(|&i| !(i + 1..labels.len()).any(|j| lmd[j] == lmd[i]))
            .collect();
        keyroots.sort_unstable();
        PostOrder {
            labels,
            lmd,
            keyroots,
        }
    }
}

/// Appends the subtree at `tokens[*at]` in post-order; returns its leftmost leaf's index.
fn walk(
    grammar: &Grammar,
    tokens: &[usize],
    at: &mut usize,
    labels: &mut Vec<usize>,
    lmd: &mut Vec<usize>,
) -> usize {
    let Some(&tok) = tokens.get(*at) else {
        return labels.len();
    };
    *at += 1;
    let arity = grammar.productions().get(tok).map_or(0, |p| p.rhs.len());
    let mut leftmost = None;
    for _ in 0..arity {
        let l = walk(grammar, tokens, at, labels, lmd);
        leftmost.get_or_insert(l);
    }
    let me = labels.len();
    labels.push(tok);
    let l = leftmost.unwrap_or(me);
    lmd.push(l);
    l
}

/// Unit-cost tree-edit distance (Zhang & Shasha 1989).
pub fn tree_edit_distance(a: &PostOrder, b: &PostOrder) -> usize {
    let (n, m) = (a.labels.len(), b.labels.len());
    if n == 0 || m == 0 {
        return n + m;
    }
    let mut td = vec![0usize; n * m];
    for &i in &a.keyroots {
        for &j in &b.keyroots {
            let (li, lj) = (a.lmd[i], b.lmd[j]);
            let (rows, cols) = (i - li + 2, j - lj + 2);
            let mut fd = vec![0usize; rows * cols];
            for x in 1..rows {
                fd[x * cols] = fd[(x - 1) * cols] + 1;
            }
            for y in 1..cols {
                fd[y] = fd[y - 1] + 1;
            }
            for i1 in li..=i {
                for j1 in lj..=j {
                    let (x, y) = (i1 - li + 1, j1 - lj + 1);
                    let del = fd[(x - 1) * cols + y] + 1;
                    let ins = fd[x * cols + y - 1] + 1;
                    fd[x * cols + y] = if a.lmd[i1] == li && b.lmd[j1] == lj {
                        let sub =
                            fd[(x - 1) * cols + y - 1] + usize::from(a.labels[i1] != b.labels[j1]);
                        let v = del.min(ins).min(sub);
                        td[i1 * m + j1] = v;
                        v
                    } else {
                        let (px, py) = (a.lmd[i1] - li, b.lmd[j1] - lj);
                        del.min(ins).min(fd[px * cols + py] + td[i1 * m + j1])
                    };
                }
            }
        }
    }
    td[(n - 1) * m + m - 1]
}

#[cfg(test)]
mod tests {
    use super::*;
    use clarify_logic::grammar::Logic;
    use clarify_logic::ltl::Ltl;

    fn tree(f: &Ltl) -> PostOrder {
        let g = Grammar::ltl_city();
        let v = Vocabulary::synthetic(Logic::Ltl, 4);
        PostOrder::new(&g, &g.encode_ltl(f, &v).unwrap())
    }

    #[test]
    fn tree_edit_distance_counts_relabels_inserts_and_deletes() {
        let a = Ltl::finally(Ltl::prop("slot_0"));
        let b = Ltl::finally(Ltl::prop("slot_1"));
        let c = Ltl::finally(Ltl::not(Ltl::prop("slot_0")));
        let d = Ltl::and(
            Ltl::finally(Ltl::prop("slot_0")),
            Ltl::globally(Ltl::prop("slot_2")),
        );
        assert_eq!(tree_edit_distance(&tree(&a), &tree(&a)), 0);
        assert_eq!(tree_edit_distance(&tree(&a), &tree(&b)), 1);
        assert_eq!(tree_edit_distance(&tree(&a), &tree(&c)), 1);
        assert_eq!(tree_edit_distance(&tree(&a), &tree(&d)), 3);
        assert_eq!(tree_edit_distance(&tree(&d), &tree(&a)), 3);
    }

    #[test]
    fn kl_per_dimension_reads_the_posterior_heads() {
        let grammar = Grammar::ltl_city();
        let mut vae = Vae::new(crate::model::ModelConfig::tiny(64), grammar.clone(), 3);
        // With zero heads every posterior is the prior, except where a bias moves it.
        vae.weights.mu.0.clear();
        vae.weights.logvar.0.clear();
        vae.weights.mu.1.clear();
        vae.weights.logvar.1.clear();
        vae.weights.mu.1.data[0] = 2.0;
        vae.weights.logvar.1.data[1] = -2.0;
        let v = Vocabulary::synthetic(Logic::Ltl, 4);
        let seqs = vec![
            grammar
                .encode_ltl(&Ltl::finally(Ltl::prop("slot_0")), &v)
                .unwrap(),
            grammar
                .encode_ltl(&Ltl::globally(Ltl::prop("slot_1")), &v)
                .unwrap(),
        ];
        let kl = kl_per_dimension(&vae, &seqs);
        assert_eq!(kl.len(), 16);
        assert!((kl[0] - 2.0).abs() < 1e-6, "{kl:?}");
        let expected = 0.5 * ((-2.0_f64).exp() - 1.0 + 2.0);
        assert!((kl[1] - expected).abs() < 1e-6, "{kl:?}");
        assert!(kl[2..].iter().all(|k| k.abs() < 1e-9), "{kl:?}");
    }

    #[test]
    fn spearman_is_one_for_monotone_and_minus_one_for_reversed() {
        let x = [1.0, 2.0, 3.0, 4.0];
        assert!((spearman(&x, &[10.0, 20.0, 30.0, 45.0]) - 1.0).abs() < 1e-12);
        assert!((spearman(&x, &[4.0, 3.0, 2.0, 1.0]) + 1.0).abs() < 1e-12);
    }
}
