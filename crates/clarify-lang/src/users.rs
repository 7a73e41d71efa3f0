//! Simulated users (paper §VII-A): a rule-based proxy conditioned on the ground truth φ*. It
//! gives the initial ambiguous instruction, answers each question about one aspect only (low
//! initiative), truthfully with respect to φ* (up to an optional answer-noise rate), in varied
//! free text, and approves a plan iff the plan satisfies φ* — a check the integrator supplies
//! (the planner's plan type and the exact semantics live in other crates).

use clarify_bal::{BoxError, Question, Turn, User};
use clarify_logic::Spec;
use clarify_scene::Scene;
use rand::Rng;
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;

use crate::aspects::Aspects;
use crate::grounding::describe;
use crate::instruction::analyse;
use crate::question::{goal_clause, summary, window_words};
use crate::text::seconds;
use crate::vocab::Vocabulary;

/// Settings of the rule-based user.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UserConfig {
    /// Seed for phrasing and noise.
    pub seed: u64,
    /// Probability that an answer is wrong about its aspect (0 = always truthful).
    pub noise: f64,
}

impl Default for UserConfig {
    fn default() -> Self {
        UserConfig {
            seed: 0,
            noise: 0.0,
        }
    }
}

/// Decides whether a plan satisfies φ* (exact semantics), bound by the integrator.
pub type Judge<P> = Box<dyn FnMut(&P) -> Result<bool, BoxError>>;

/// The rule-based simulated user.
pub struct RuleUser<P> {
    vocab: Vocabulary,
    truth: Aspects,
    instruction: String,
    rng: ChaCha8Rng,
    noise: f64,
    judge: Judge<P>,
    volunteered: usize,
}

impl<P> RuleUser<P> {
    /// A user who means `truth`, said `instruction`, and judges plans with `judge`.
    pub fn new(
        scene: &Scene,
        truth: &Spec,
        instruction: impl Into<String>,
        config: UserConfig,
        judge: Judge<P>,
    ) -> Self {
        let vocab = Vocabulary::from_scene(scene);
        let truth = Aspects::of(truth, &vocab);
        RuleUser {
            vocab,
            truth,
            instruction: instruction.into(),
            rng: ChaCha8Rng::seed_from_u64(config.seed),
            noise: config.noise.clamp(0.0, 1.0),
            judge,
            volunteered: 0,
        }
    }

    /// The initial ambiguous instruction.
    pub fn instruction(&self) -> &str {
        &self.instruction
    }

    /// Answers a question in free text (the [`User::answer`] logic, without the dialogue).
    pub fn reply(&mut self, question: &Question) -> String {
        let noisy = self.noise > 0.0 && self.rng.gen_bool(self.noise);
        let mentioned = self.mentioned(&question.text);
        let core = match question.attribute.as_str() {
            "object" => self.object(&mentioned, noisy),
            "avoid" => self.avoid(&mentioned, noisy),
            "order" => self.order(&mentioned, noisy),
            "time_window" => self.window(&mentioned, noisy),
            "stay" => self.stay(&mentioned, noisy),
            "choice" => self.choice(noisy),
            "repeat" => self.repeat(&mentioned, noisy),
            "open" => self.volunteer(),
            "confirm" => self.confirm(&question.text),
            _ => self.pick(&["Yes.", "Yes, that's right.", "Sounds good."]),
        };
        self.decorate(core)
    }

    /// Referent ids the question names, in order (each mention's best match).
    fn mentioned(&self, text: &str) -> Vec<String> {
        let mut out: Vec<String> = Vec::new();
        for m in analyse(&self.vocab, text).mentions {
            if let Some(best) = m.matches.first()
                && !out.contains(&best.id)
            {
                out.push(best.id.clone());
            }
        }
        out
    }

    fn pick(&mut self, options: &[&str]) -> String {
        options
            .choose(&mut self.rng)
            .copied()
            .unwrap_or("")
            .to_string()
    }

    fn decorate(&mut self, core: String) -> String {
        let pre = self.pick(&["", "", "", "Hmm, ", "Well, ", "Oh, ", "I think "]);
        if pre.is_empty() {
            return core;
        }
        let mut chars = core.chars();
        let lowered = match chars.next() {
            Some(c) if !core.starts_with("I ") && !core.starts_with("I'") => {
                c.to_lowercase().collect::<String>() + chars.as_str()
            }
            _ => core.clone(),
        };
        format!("{pre}{lowered}")
    }

    fn object(&mut self, mentioned: &[String], noisy: bool) -> String {
        let goals = self.truth.goal_ids();
        let inside: Vec<String> = mentioned
            .iter()
            .filter(|m| goals.contains(m))
            .cloned()
            .collect();
        if mentioned.len() == 1 {
            let yes = inside.len() == 1;
            let yes = yes != noisy;
            let d = describe(&self.vocab, &mentioned[0], &[]);
            return if yes {
                self.pick(&[
                    "Yes.",
                    "Yes, please.",
                    "Yes, that one too.",
                    "Yep, include it.",
                ])
            } else {
                let t = self.pick(&[
                    "No, not {d}.",
                    "No.",
                    "No, leave {d} out.",
                    "Nope, skip that one.",
                ]);
                t.replace("{d}", &d)
            };
        }
        let choice = if noisy {
            mentioned.iter().find(|m| !goals.contains(m)).cloned()
        } else {
            inside.first().cloned()
        };
        match choice {
            Some(id) => {
                let d = describe(&self.vocab, &id, mentioned);
                let t = self.pick(&[
                    "{d}.",
                    "I meant {d}.",
                    "{d}, please.",
                    "The one I want is {d}.",
                    "Definitely {d}.",
                    "Go for {d}.",
                ]);
                capitalise(&t.replace("{d}", &d))
            }
            None => {
                // neither: name the goal most like the mentioned ones
                let same_name = |g: &String| {
                    mentioned.iter().any(|m| {
                        self.vocab.get(m).map(|r| &r.name) == self.vocab.get(g).map(|r| &r.name)
                    })
                };
                // The goal the user meant by the phrase these options were read from.
                let meant = analyse(&self.vocab, &self.instruction)
                    .mentions
                    .into_iter()
                    .filter(|m| m.matches.iter().any(|x| mentioned.contains(&x.id)))
                    .flat_map(|m| m.matches.into_iter().map(|x| x.id))
                    .find(|id| goals.contains(id) && !mentioned.contains(id));
                let target = meant.or_else(|| {
                    goals
                        .iter()
                        .find(|g| same_name(g) && !mentioned.contains(g))
                        .or_else(|| goals.iter().find(|g| !mentioned.contains(g)))
                        .cloned()
                });
                match target {
                    Some(g) => {
                        let d = describe(&self.vocab, &g, &[]);
                        let t = self.pick(&[
                            "Neither, I meant {d}.",
                            "Neither of those. It's {d}.",
                            "None of them, {d}.",
                        ]);
                        t.replace("{d}", &d)
                    }
                    None => "Neither.".into(),
                }
            }
        }
    }

    fn avoid(&mut self, mentioned: &[String], noisy: bool) -> String {
        let Some(z) = mentioned.first() else {
            return "No, nothing in particular.".into();
        };
        let yes = self.truth.avoid.contains(z) != noisy;
        if yes {
            self.pick(&[
                "Yes, keep away from it.",
                "Yes, please stay clear of it.",
                "Yes.",
                "Definitely, avoid it.",
                "Yes, be careful around it.",
            ])
        } else {
            self.pick(&[
                "No, that's fine.",
                "No, it doesn't matter.",
                "No.",
                "No need, it's not a problem.",
            ])
        }
    }

    fn order(&mut self, mentioned: &[String], noisy: bool) -> String {
        let [a, b, ..] = mentioned else {
            return "Any order is fine.".into();
        };
        let ab = self.truth.before.contains(&(a.clone(), b.clone()));
        let ba = self.truth.before.contains(&(b.clone(), a.clone()));
        let first = match (ab, ba, noisy) {
            (true, _, false) | (false, true, true) => Some(a),
            (_, true, false) | (true, false, true) => Some(b),
            _ => None,
        };
        let pair = [a.clone(), b.clone()];
        match first {
            Some(f) => {
                let other = if f == a { b } else { a };
                let d = describe(&self.vocab, f, &pair);
                let o = describe(&self.vocab, other, &pair);
                let t = self.pick(&[
                    "{d} first.",
                    "Start with {d}.",
                    "{d} first, then {o}.",
                    "First {d}, then {o}.",
                    "{d} has to come first.",
                ]);
                capitalise(&t.replace("{d}", &d).replace("{o}", &o))
            }
            None => self.pick(&[
                "Any order is fine.",
                "The order doesn't matter.",
                "Either order works for me.",
                "Whichever, any order.",
            ]),
        }
    }

    fn window(&mut self, mentioned: &[String], noisy: bool) -> String {
        let Some(g) = mentioned.first() else {
            return "Any time is fine.".into();
        };
        let w = self.truth.goals.get(g).and_then(|x| x.window);
        let w = if noisy {
            let h = self.vocab.horizon;
            Some(clarify_logic::stl::Interval::new(
                0.0,
                self.vocab.snap(h * self.rng.gen_range(0.2..0.9)),
            ))
        } else {
            w
        };
        let words = window_words(w, self.vocab.horizon);
        if words == "at any time" {
            return self.pick(&[
                "Any time is fine.",
                "There's no rush.",
                "Whenever, no deadline.",
            ]);
        }
        let t = self.pick(&[
            "{w}.",
            "I need it {w}.",
            "It should happen {w}.",
            "Please do it {w}.",
        ]);
        capitalise(&t.replace("{w}", &words))
    }

    fn stay(&mut self, mentioned: &[String], noisy: bool) -> String {
        let s = mentioned
            .first()
            .and_then(|g| self.truth.goals.get(g))
            .and_then(|g| g.stay);
        let s = if noisy {
            s.xor(Some(self.vocab.dt * 4.0))
        } else {
            s
        };
        match s {
            Some(d) => {
                let t = self.pick(&[
                    "Stay there for {d}.",
                    "Hold it there for {d}.",
                    "Please wait there for {d}.",
                    "About {d}, stay there for {d}.",
                ]);
                t.replace("{d}", &seconds(d))
            }
            None => self.pick(&[
                "Just touch it and move on.",
                "No need to stay.",
                "Just reach it, then move on.",
            ]),
        }
    }

    fn choice(&mut self, noisy: bool) -> String {
        if self.truth.choice != noisy {
            self.pick(&[
                "Any one of them is enough.",
                "Just one of them will do.",
                "One is enough.",
            ])
        } else {
            self.pick(&[
                "I need all of them.",
                "All of them, please.",
                "Every one of them.",
            ])
        }
    }

    /// A summary read back to the user: agreed to only when it is φ*'s own summary; otherwise
    /// corrected with the first thing wrong in it (a goal missing, mistimed or extra, then the
    /// alternatives, an avoidance or an order), as an open answer.
    fn confirm(&mut self, text: &str) -> String {
        if text.contains(&summary(&self.vocab, &self.truth)) {
            return self.pick(&["Yes.", "Yes, that's right.", "Sounds good."]);
        }
        let fact = self.correction(text).unwrap_or_else(|| self.volunteer());
        format!("Not quite. {fact}")
    }

    /// The first fact of φ* a read-back summary gets wrong, said the way an instruction would.
    fn correction(&self, text: &str) -> Option<String> {
        let d = |id: &str| describe(&self.vocab, id, &[]);
        for g in self.truth.goal_ids() {
            if !has_clause(text, &format!("go to {}", d(&g)), false) {
                return Some(format!("I want you to go to {}.", d(&g)));
            }
            let clause = goal_clause(&self.vocab, &self.truth, &g);
            if !has_clause(text, &clause, true) {
                return Some(format!("{}.", capitalise(&clause)));
            }
        }
        if let Some(extra) = self.vocab.referents.iter().find(|r| {
            !self.truth.goals.contains_key(&r.id)
                && has_clause(text, &format!("go to {}", d(&r.id)), false)
        }) {
            return Some(format!("Skip {}.", d(&extra.id)));
        }
        // Whether one goal will do changes what the robot must reach at all, so it comes before
        // the details of how to get there.
        let alternatives = text.contains(" or go to ");
        if self.truth.choice && !alternatives {
            return Some("Just one of them is enough.".into());
        }
        if !self.truth.choice && alternatives {
            return Some("I need all of them.".into());
        }
        if let Some(z) = self.truth.avoid.iter().find(|z| !text.contains(&d(z))) {
            return Some(format!("Stay away from {}.", d(z)));
        }
        for (x, y) in &self.truth.before {
            if !text.contains(&format!("{} before {}", d(x), d(y))) {
                return Some(format!("Go to {} before {}.", d(x), d(y)));
            }
        }
        None
    }

    /// One aspect of φ* for an open question, a different one each time (low initiative).
    fn volunteer(&mut self) -> String {
        let mut facts: Vec<String> = Vec::new();
        for z in &self.truth.avoid {
            facts.push(format!("Stay away from {}.", describe(&self.vocab, z, &[])));
        }
        for (g, a) in &self.truth.goals {
            let w = window_words(a.window, self.vocab.horizon);
            if w != "at any time" {
                facts.push(format!("Go to {} {w}.", describe(&self.vocab, g, &[])));
            }
            if let Some(d) = a.stay {
                facts.push(format!(
                    "At {}, stay there for {}.",
                    describe(&self.vocab, g, &[]),
                    seconds(d)
                ));
            }
        }
        for (x, y) in &self.truth.before {
            // Scene-wide descriptions: an open answer has no question narrowing the objects.
            facts.push(format!(
                "Go to {} before {}.",
                describe(&self.vocab, x, &[]),
                describe(&self.vocab, y, &[])
            ));
        }
        if self.truth.choice {
            facts.push("Just one of them is enough.".into());
        }
        for g in &self.truth.repeat {
            facts.push(format!(
                "Keep visiting {} forever.",
                describe(&self.vocab, g, &[])
            ));
        }
        for g in self.truth.goal_ids() {
            facts.push(format!(
                "I want you to go to {}.",
                describe(&self.vocab, &g, &[])
            ));
        }
        let k = self.volunteered;
        self.volunteered += 1;
        facts
            .get(k % facts.len().max(1))
            .cloned()
            .unwrap_or_else(|| "No, that's all.".into())
    }

    fn repeat(&mut self, mentioned: &[String], noisy: bool) -> String {
        let yes = mentioned
            .first()
            .is_some_and(|g| self.truth.repeat.contains(g))
            != noisy;
        if yes {
            self.pick(&[
                "Keep coming back to it forever.",
                "Over and over, please.",
                "Repeatedly, yes, forever.",
            ])
        } else {
            self.pick(&["Once is enough.", "Just one time.", "A single visit, once."])
        }
    }
}

/// Whether `text` holds `clause` as a whole clause of a summary, not the start of a longer
/// description; `exact` also rules out a clause with more to it (a window, a stay).
fn has_clause(text: &str, clause: &str, exact: bool) -> bool {
    text.match_indices(clause).any(|(i, _)| {
        let after = &text[i + clause.len()..];
        let ends = after.is_empty()
            || after.starts_with(',')
            || after.starts_with('.')
            || after.starts_with(" and go to ")
            || after.starts_with(" or go to ");
        let qualified = [" between ", " within ", " after ", " and stay ", " again"]
            .iter()
            .any(|p| after.starts_with(p));
        ends || (!exact && qualified)
    })
}

fn capitalise(s: &str) -> String {
    let mut c = s.chars();
    match c.next() {
        Some(f) => f.to_uppercase().collect::<String>() + c.as_str(),
        None => String::new(),
    }
}

impl<P> User<P> for RuleUser<P> {
    fn answer(&mut self, question: &Question, _dialogue: &[Turn]) -> Result<String, BoxError> {
        Ok(self.reply(question))
    }

    fn approves(&mut self, plan: &P) -> Result<bool, BoxError> {
        (self.judge)(plan)
    }
}
