//! The LLM backends against a local mock server with recorded replies (tests/data/llm/):
//! structured-output parsing, the repair loop, error paths (timeout, 500, invalid JSON, an
//! object not in the scene), the three wire formats, the cache, and that no API key appears
//! in the transcript or an error. No test needs a network.

use clarify_bal::LanguageModule;
use clarify_lang::llm::{BackendConfig, HttpLlm, LlmLanguage, Provider};
use clarify_lang::vocab::Vocabulary;
use serde_json::{Value, json};
use tokio::runtime::Runtime;
use wiremock::matchers::{method, path};
use wiremock::{Mock, MockServer, ResponseTemplate};

fn openai_reply(content: &str) -> Value {
    json!({"choices": [{"index": 0, "message": {"role": "assistant", "content": content}, "finish_reason": "stop"}]})
}

fn recorded(name: &str) -> String {
    let p = format!("{}/tests/data/llm/{name}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("fixture {p}: {e}"))
}

struct Fixture {
    rt: Runtime,
    server: MockServer,
}

impl Fixture {
    fn new() -> Self {
        let rt = Runtime::new().expect("a tokio runtime");
        let server = rt.block_on(MockServer::start());
        Fixture { rt, server }
    }

    fn mount(&self, mock: Mock) {
        self.rt.block_on(mock.mount(&self.server));
    }

    fn requests(&self) -> Vec<Value> {
        self.rt
            .block_on(self.server.received_requests())
            .unwrap_or_default()
            .iter()
            .map(|r| serde_json::from_slice(&r.body).unwrap_or(Value::Null))
            .collect()
    }

    fn backend(&self, provider: Provider) -> BackendConfig {
        let mut b = BackendConfig::new(provider, "test-model");
        b.base_url = Some(self.server.uri());
        b.api_key_env = Some("CLARIFY_TEST_NO_SUCH_KEY".into());
        b.backoff_ms = 10;
        b.max_retries = 2;
        b.timeout_s = 5.0;
        b
    }
}

fn city_module(backend: BackendConfig) -> LlmLanguage {
    let scene = clarify_scene::load("city:boston").expect("boston map");
    let client = HttpLlm::new(backend).expect("client");
    LlmLanguage::new(Vocabulary::from_scene(&scene), Box::new(client))
}

#[test]
fn an_openai_structured_reply_is_parsed_and_grounded() {
    let f = Fixture::new();
    f.mount(
        Mock::given(method("POST"))
            .and(path("/chat/completions"))
            .respond_with(
                ResponseTemplate::new(200).set_body_string(recorded("openai_candidates.json")),
            ),
    );
    let mut lang = city_module(f.backend(Provider::OpenAi));
    let c = lang
        .propose("go to Panera and then the bank, never Chinatown")
        .expect("parsed");
    assert_eq!(c.len(), 2);
    assert!(c[0].prior >= c[1].prior);
    let body = &f.requests()[0];
    assert_eq!(body["response_format"]["type"], "json_schema");
    assert_eq!(body["response_format"]["json_schema"]["strict"], true);
    let system = body["messages"][0]["content"]
        .as_str()
        .expect("system prompt");
    assert!(system.contains("panera_bread") && system.contains("Grammar"));
}

#[test]
fn invalid_json_is_re_prompted_with_the_error() {
    let f = Fixture::new();
    f.mount(
        Mock::given(method("POST"))
            .respond_with(
                ResponseTemplate::new(200)
                    .set_body_json(openai_reply("Sure! Here are candidates: F panera_bread")),
            )
            .up_to_n_times(1),
    );
    f.mount(
        Mock::given(method("POST")).respond_with(ResponseTemplate::new(200).set_body_json(
            openai_reply(r#"{"candidates":[{"spec":"F panera_bread","prior":0.9}]}"#),
        )),
    );
    let mut lang = city_module(f.backend(Provider::OpenAi));
    let c = lang.propose("go to Panera").expect("repaired");
    assert_eq!(c.len(), 1);
    let reqs = f.requests();
    assert_eq!(reqs.len(), 2);
    let repair = reqs[1]["messages"]
        .as_array()
        .expect("messages")
        .last()
        .expect("a repair message")
        .clone();
    assert!(
        repair["content"]
            .as_str()
            .unwrap_or("")
            .contains("not valid JSON"),
        "{repair}"
    );
}

#[test]
fn an_object_not_in_the_scene_is_named_in_the_repair_prompt() {
    let f = Fixture::new();
    f.mount(
        Mock::given(method("POST"))
            .respond_with(
                ResponseTemplate::new(200).set_body_string(recorded("openai_unknown_object.json")),
            )
            .up_to_n_times(1),
    );
    f.mount(
        Mock::given(method("POST")).respond_with(ResponseTemplate::new(200).set_body_json(
            openai_reply(r#"{"candidates":[{"spec":"F dumpling_cafe","prior":0.7}]}"#),
        )),
    );
    let mut lang = city_module(f.backend(Provider::OpenAi));
    lang.propose("get dumplings").expect("repaired");
    let reqs = f.requests();
    let last = reqs[1]["messages"]
        .as_array()
        .and_then(|m| m.last())
        .cloned()
        .unwrap_or(Value::Null);
    assert!(
        last["content"]
            .as_str()
            .unwrap_or("")
            .contains("`ghost_cafe` is not a landmark id"),
        "{last}"
    );
}

#[test]
fn replies_that_never_ground_fail_after_two_repairs() {
    let f = Fixture::new();
    f.mount(
        Mock::given(method("POST"))
            .respond_with(
                ResponseTemplate::new(200).set_body_string(recorded("openai_unknown_object.json")),
            )
            .expect(3),
    );
    let mut lang = city_module(f.backend(Provider::OpenAi));
    let err = lang.propose("get dumplings").expect_err("never grounds");
    assert!(err.to_string().contains("after 3 attempts"), "{err}");
    assert_eq!(f.requests().len(), 3);
}

#[test]
fn a_server_error_is_retried_with_backoff() {
    let f = Fixture::new();
    f.mount(
        Mock::given(method("POST"))
            .respond_with(ResponseTemplate::new(500).set_body_string("overloaded"))
            .up_to_n_times(1),
    );
    f.mount(
        Mock::given(method("POST"))
            .respond_with(ResponseTemplate::new(429).insert_header("retry-after", "0"))
            .up_to_n_times(1),
    );
    f.mount(Mock::given(method("POST")).respond_with(
        ResponseTemplate::new(200).set_body_string(recorded("openai_candidates.json")),
    ));
    let mut lang = city_module(f.backend(Provider::OpenAi));
    assert!(lang.propose("go to Panera").is_ok());
    assert_eq!(f.requests().len(), 3);
}

#[test]
fn a_timeout_is_retried_then_reported() {
    let f = Fixture::new();
    f.mount(
        Mock::given(method("POST")).respond_with(
            ResponseTemplate::new(200)
                .set_body_json(openai_reply("{}"))
                .set_delay(std::time::Duration::from_millis(1500)),
        ),
    );
    let mut backend = f.backend(Provider::OpenAi);
    backend.timeout_s = 0.2;
    backend.max_retries = 1;
    let mut lang = city_module(backend);
    let err = lang.propose("go to Panera").expect_err("times out");
    assert!(err.to_string().contains("timed out"), "{err}");
    assert_eq!(f.requests().len(), 2);
}

#[test]
fn a_client_error_is_not_retried_and_never_shows_the_key() {
    let Ok(key) = std::env::var("HOME").map(|h| h.trim().to_string()) else {
        return;
    };
    if key.len() < 4 {
        return;
    }
    let f = Fixture::new();
    f.mount(
        Mock::given(method("POST"))
            .respond_with(
                ResponseTemplate::new(401).set_body_string(format!("invalid api key {key}")),
            )
            .expect(1),
    );
    let mut backend = f.backend(Provider::OpenAi);
    backend.api_key_env = Some("HOME".into());
    let client = HttpLlm::new(backend).expect("client");
    let scene = clarify_scene::load("city:boston").expect("boston map");
    let vocab = Vocabulary::from_scene(&scene);
    use clarify_lang::llm::LlmClient;
    let err = client
        .complete(
            "system",
            &[clarify_lang::llm::Message::user("hi")],
            "x",
            &json!({}),
        )
        .expect_err("401");
    let text = err.to_string();
    assert!(
        text.contains("401") && text.contains("***") && !text.contains(&key),
        "{text}"
    );
    let journal = serde_json::to_string(&client.transcript()).expect("serialisable");
    assert!(!journal.contains(&key));
    let received =
        f.rt.block_on(f.server.received_requests())
            .unwrap_or_default();
    let auth = received[0]
        .headers
        .get("authorization")
        .and_then(|v| v.to_str().ok())
        .unwrap_or("");
    assert_eq!(
        auth,
        format!("Bearer {key}"),
        "the key is sent, in the header only"
    );
    drop(vocab);
}

#[test]
fn anthropic_and_gemini_native_formats_round_trip() {
    let f = Fixture::new();
    f.mount(
        Mock::given(method("POST"))
            .and(path("/messages"))
            .respond_with(
                ResponseTemplate::new(200).set_body_string(recorded("anthropic_candidates.json")),
            ),
    );
    f.mount(
        Mock::given(method("POST"))
            .and(path("/models/test-model:generateContent"))
            .respond_with(
                ResponseTemplate::new(200).set_body_string(recorded("gemini_candidates.json")),
            ),
    );
    let mut a = city_module(f.backend(Provider::Anthropic));
    assert_eq!(a.propose("go to Seybolt Park").expect("anthropic").len(), 1);
    let mut g = city_module(f.backend(Provider::Gemini));
    assert_eq!(g.propose("go to Seybolt Park").expect("gemini").len(), 1);
    let reqs = f.requests();
    assert_eq!(reqs[0]["output_config"]["format"]["type"], "json_schema");
    assert!(reqs[0]["max_tokens"].as_u64().is_some());
    assert_eq!(
        reqs[1]["generationConfig"]["responseMimeType"],
        "application/json"
    );
    assert!(reqs[1]["generationConfig"]["responseJsonSchema"].is_object());
}

#[test]
fn identical_requests_are_answered_from_the_cache() {
    let f = Fixture::new();
    f.mount(
        Mock::given(method("POST"))
            .respond_with(
                ResponseTemplate::new(200).set_body_string(recorded("openai_candidates.json")),
            )
            .expect(1),
    );
    let mut lang = city_module(f.backend(Provider::OpenAi));
    let a = lang.propose("go to Panera").expect("first");
    let b = lang.propose("go to Panera").expect("cached");
    assert_eq!(a, b);
    assert_eq!(f.requests().len(), 1);
}

#[test]
fn questions_and_scores_are_read_from_structured_replies() {
    let f = Fixture::new();
    f.mount(
        Mock::given(method("POST"))
            .respond_with(ResponseTemplate::new(200).set_body_json(openai_reply(
                r#"{"question":"Should I stop at Citibank first?","attribute":"order"}"#,
            )))
            .up_to_n_times(1),
    );
    f.mount(
        Mock::given(method("POST"))
            .respond_with(
                ResponseTemplate::new(200)
                    .set_body_json(openai_reply(r#"{"best":1.5,"challenger":0.2}"#)),
            )
            .up_to_n_times(1),
    );
    f.mount(Mock::given(method("POST")).respond_with(
        ResponseTemplate::new(200).set_body_json(openai_reply(r#"{"best":0.9,"challenger":0.2}"#)),
    ));
    let mut lang = city_module(f.backend(Provider::OpenAi));
    let best = clarify_logic::Spec::Ltl(
        clarify_logic::ltl::parse("F (citibank & F panera_bread)").expect("ltl"),
    );
    let other = clarify_logic::Spec::Ltl(
        clarify_logic::ltl::parse("F (panera_bread & F citibank)").expect("ltl"),
    );
    let q = lang.ask(&best, &other, &[]).expect("question");
    assert_eq!(q.attribute, "order");
    let (u, v) = lang
        .score(&best, &other, &q, "yes, the bank first")
        .expect("a score in range after one repair");
    assert_eq!((u, v), (0.9, 0.2));
}
