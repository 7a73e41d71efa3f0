//! `clarify serve`: the web front end — a single page served from the binary and a JSON API
//! under `/api/` that the page and scripts share. Bound to loopback unless told otherwise.

use std::collections::HashMap;
use std::net::SocketAddr;
use std::sync::{Arc, Mutex};

use axum::extract::{DefaultBodyLimit, Path, Query, State};
use axum::http::StatusCode;
use axum::response::{Html, IntoResponse, Response};
use axum::routing::{get, post};
use axum::{Json, Router};
use clarify_bench::interactive::{Interactive, InteractiveOptions};
use serde::Deserialize;
use serde_json::{Value, json};

use crate::failure::{CmdResult, bad_input, internal};

const PAGE: &str = include_str!("../web/index.html");
/// Scene files are small; anything larger than this is refused with 413.
const BODY_LIMIT: usize = 2 * 1024 * 1024;
/// Concurrent episodes kept in memory; the oldest is dropped past this.
const MAX_EPISODES: usize = 256;

/// Arguments of `clarify serve`.
#[derive(clap::Args)]
pub struct ServeArgs {
    /// Address to listen on (loopback by default; anything else exposes the UI to the network).
    #[arg(long, default_value = "127.0.0.1:8080")]
    addr: String,
    /// Language backend for new episodes.
    #[arg(long, default_value = "offline")]
    language: String,
}

struct Episodes {
    next: u64,
    order: Vec<String>,
    map: HashMap<String, Interactive>,
}

#[derive(Clone)]
struct AppState {
    episodes: Arc<Mutex<Episodes>>,
    language: String,
}

/// An API failure: a status and a message for the client, never a stack trace.
struct ApiError(StatusCode, String);

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        (self.0, Json(json!({ "error": self.1 }))).into_response()
    }
}

fn client_error(e: impl std::fmt::Display) -> ApiError {
    ApiError(StatusCode::BAD_REQUEST, e.to_string())
}

fn lock(state: &AppState) -> Result<std::sync::MutexGuard<'_, Episodes>, ApiError> {
    state.episodes.lock().map_err(|_| {
        ApiError(
            StatusCode::INTERNAL_SERVER_ERROR,
            "episode store unavailable".into(),
        )
    })
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct StartRequest {
    scene: Option<String>,
    scene_file: Option<Value>,
    instruction: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct AnswerRequest {
    answer: String,
}

#[derive(Deserialize)]
struct ExampleQuery {
    scene: String,
    seed: Option<u64>,
}

async fn page() -> Html<&'static str> {
    Html(PAGE)
}

async fn scenes() -> Json<Value> {
    Json(json!({ "scenes": clarify_bench::interactive::builtin_scene_names() }))
}

async fn example(Query(q): Query<ExampleQuery>) -> Result<Json<Value>, ApiError> {
    let task = clarify_bench::interactive::example_task(&q.scene, q.seed.unwrap_or(1))
        .map_err(client_error)?;
    Ok(Json(task))
}

async fn start(
    State(state): State<AppState>,
    Json(req): Json<StartRequest>,
) -> Result<Json<Value>, ApiError> {
    if req.instruction.trim().is_empty() {
        return Err(client_error(
            "the instruction is empty: say what the robot should do",
        ));
    }
    let scene = match (req.scene, req.scene_file) {
        (_, Some(file)) => {
            clarify_bench::interactive::scene_from_json(file).map_err(client_error)?
        }
        (Some(name), None) => clarify_scene::load(&name).map_err(client_error)?,
        (None, None) => {
            return Err(client_error(
                "give a built-in 'scene' name or a 'scene_file'",
            ));
        }
    };
    let options = InteractiveOptions {
        language: state.language.clone(),
        ..InteractiveOptions::default()
    };
    let instruction = req.instruction;
    let ep = tokio::task::spawn_blocking(move || Interactive::start(scene, &instruction, options))
        .await
        .map_err(|_| {
            ApiError(
                StatusCode::INTERNAL_SERVER_ERROR,
                "the episode worker stopped".into(),
            )
        })?
        .map_err(client_error)?;
    let mut store = lock(&state)?;
    store.next += 1;
    let id = format!("e{}", store.next);
    let view = ep.view(&id);
    store.order.push(id.clone());
    store.map.insert(id, ep);
    while store.order.len() > MAX_EPISODES {
        let old = store.order.remove(0);
        store.map.remove(&old);
    }
    Ok(Json(view))
}

fn with_episode<T>(
    state: &AppState,
    id: &str,
    f: impl FnOnce(&mut Interactive) -> Result<T, ApiError>,
) -> Result<T, ApiError> {
    let mut store = lock(state)?;
    let ep = store.map.get_mut(id).ok_or_else(|| {
        ApiError(
            StatusCode::NOT_FOUND,
            format!("no episode '{id}': start one with POST /api/episodes"),
        )
    })?;
    f(ep)
}

async fn get_episode(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<Json<Value>, ApiError> {
    with_episode(&state, &id, |ep| Ok(Json(ep.view(&id))))
}

/// `GET /api/episodes/{id}/plan`: the current plan with its whole trajectory, so a script can
/// check it against its own specification with the exact semantics.
async fn get_plan(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<Json<Value>, ApiError> {
    with_episode(&state, &id, |ep| {
        let plan = ep.current_plan().ok_or_else(|| {
            ApiError(
                StatusCode::CONFLICT,
                "the current reading has no feasible plan yet".into(),
            )
        })?;
        let trajectory = serde_json::to_value(&plan.0.trajectory).map_err(|_| {
            ApiError(
                StatusCode::INTERNAL_SERVER_ERROR,
                "the plan could not be written as JSON".into(),
            )
        })?;
        Ok(Json(json!({
            "spec": ep.best_reading().map(|(_, spec)| spec),
            "planner": plan.0.planner,
            "robustness": crate::output::num(plan.0.robustness),
            "trajectory": trajectory,
        })))
    })
}

async fn answer(
    State(state): State<AppState>,
    Path(id): Path<String>,
    Json(req): Json<AnswerRequest>,
) -> Result<Json<Value>, ApiError> {
    let state2 = state.clone();
    let id2 = id.clone();
    tokio::task::spawn_blocking(move || {
        with_episode(&state2, &id2, |ep| {
            ep.answer(&req.answer)
                .map_err(|e| ApiError(StatusCode::CONFLICT, e.to_string()))?;
            Ok(Json(ep.view(&id2)))
        })
    })
    .await
    .map_err(|_| {
        ApiError(
            StatusCode::INTERNAL_SERVER_ERROR,
            "the episode worker stopped".into(),
        )
    })?
}

/// `POST /api/episodes/{id}/approve` with no body or `{"approved": true}` approves the plan;
/// `{"approved": false}` declines it and asks the next question.
async fn approve(
    State(state): State<AppState>,
    Path(id): Path<String>,
    body: axum::body::Bytes,
) -> Result<Json<Value>, ApiError> {
    let approved = if body.iter().all(u8::is_ascii_whitespace) {
        true
    } else {
        let v: Value = serde_json::from_slice(&body)
            .map_err(|e| client_error(format!("the body is not JSON: {e}")))?;
        match v.get("approved") {
            None => true,
            Some(Value::Bool(b)) => *b,
            Some(_) => return Err(client_error("'approved' must be true or false")),
        }
    };
    let state2 = state.clone();
    tokio::task::spawn_blocking(move || {
        with_episode(&state2, &id, |ep| {
            ep.decide(approved)
                .map_err(|e| ApiError(StatusCode::CONFLICT, e.to_string()))?;
            Ok(Json(ep.view(&id)))
        })
    })
    .await
    .map_err(|_| {
        ApiError(
            StatusCode::INTERNAL_SERVER_ERROR,
            "the episode worker stopped".into(),
        )
    })?
}

async fn simulate_answer(
    State(state): State<AppState>,
    Path(id): Path<String>,
    Json(req): Json<Value>,
) -> Result<Json<Value>, ApiError> {
    let truth = req
        .get("truth")
        .and_then(Value::as_str)
        .ok_or_else(|| client_error("give 'truth', the hidden specification"))?
        .to_string();
    with_episode(&state, &id, |ep| {
        let text = ep.simulated_answer(&truth).map_err(client_error)?;
        Ok(Json(json!({ "answer": text })))
    })
}

/// The router, separate from `run` so tests can serve it on an ephemeral port.
fn router(state: AppState) -> Router {
    Router::new()
        .route("/", get(page))
        .route("/api/scenes", get(scenes))
        .route("/api/example", get(example))
        .route("/api/episodes", post(start))
        .route("/api/episodes/{id}", get(get_episode))
        .route("/api/episodes/{id}/plan", get(get_plan))
        .route("/api/episodes/{id}/answer", post(answer))
        .route("/api/episodes/{id}/approve", post(approve))
        .route("/api/episodes/{id}/simulate", post(simulate_answer))
        .layer(DefaultBodyLimit::max(BODY_LIMIT))
        .with_state(state)
}

/// Runs `clarify serve` until Ctrl-C.
pub fn run(args: ServeArgs) -> CmdResult {
    let addr: SocketAddr = args.addr.parse().map_err(|e| {
        bad_input(anyhow::anyhow!(
            "--addr '{}' is not host:port ({e}); e.g. 127.0.0.1:8080",
            args.addr
        ))
    })?;
    let state = AppState {
        episodes: Arc::new(Mutex::new(Episodes {
            next: 0,
            order: Vec::new(),
            map: HashMap::new(),
        })),
        language: args.language,
    };
    let rt = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .map_err(internal)?;
    rt.block_on(async move {
        let listener = tokio::net::TcpListener::bind(addr)
            .await
            .map_err(|e| bad_input(anyhow::anyhow!("cannot listen on {addr}: {e}")))?;
        // The bound address, so `--addr 127.0.0.1:0` (any free port) says which port it got.
        let bound = listener.local_addr().unwrap_or(addr);
        eprintln!("Clarify web UI on http://{bound}/  (Ctrl-C stops)");
        axum::serve(listener, router(state))
            .with_graceful_shutdown(async {
                let _ = tokio::signal::ctrl_c().await;
            })
            .await
            .map_err(internal)
    })
}
