//! The web UI end to end in a real browser: `clarify serve` on a free loopback port, headless
//! Debian Chromium driven through chromedriver (WebDriver, via `fantoccini`). For a generated
//! task the test types the instruction, answers every question the page shows with the
//! rule-based simulated user's answer (computed here, from the task's hidden φ*), approves or
//! declines each plan as that user's verdict says, and finally checks through the JSON API that
//! the approved plan satisfies φ* under the exact semantics. A screenshot of the finished page is
//! saved under the target directory.
//!
//! Needs `chromium` and `chromium-driver` (`.ci/run` installs them); without them the test says
//! so on stderr and passes.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::{Ipv4Addr, TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use clarify_bal::{Question, User};
use clarify_bench::bench::feasible_task;
use clarify_bench::episode::simulated_user;
use clarify_bench::pipeline::ScenePlan;
use clarify_plan::planner::{Plan, SolverStats, Trajectory, verify};
use clarify_scene::Domain;
use clarify_scene::task::Task;
use fantoccini::{Client, ClientBuilder, Locator};
use serde_json::{Value, json};

const CHROMIUM: &str = "/usr/bin/chromium";
const CHROMEDRIVER: &str = "/usr/bin/chromedriver";
/// How long one page step (start, answer, verdict) may take on a loaded two-core machine.
const STEP_TIMEOUT: Duration = Duration::from_secs(180);
/// More page steps than this means the dialogue is not converging.
const MAX_STEPS: usize = 40;

/// A child process killed when the test ends, however it ends.
struct Guard(Child);

impl Drop for Guard {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn tools_missing() -> bool {
    let missing = [CHROMIUM, CHROMEDRIVER]
        .iter()
        .any(|p| !Path::new(p).exists());
    if missing {
        eprintln!(
            "skipped: install chromium chromium-driver (see .ci/run) to run the browser test"
        );
    }
    missing
}

fn free_port() -> u16 {
    TcpListener::bind((Ipv4Addr::LOCALHOST, 0))
        .and_then(|l| l.local_addr())
        .map(|a| a.port())
        .expect("a free loopback port")
}

fn wait_for_port(port: u16, what: &str) {
    let deadline = Instant::now() + Duration::from_secs(30);
    while TcpStream::connect((Ipv4Addr::LOCALHOST, port)).is_err() {
        assert!(Instant::now() < deadline, "{what} did not listen on {port}");
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// `clarify serve` on a port of its own choosing (`--addr 127.0.0.1:0`); the port is read from
/// the line it prints, so tests running side by side never race for one.
fn start_server() -> (Guard, u16) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_clarify"))
        .args(["serve", "--addr", "127.0.0.1:0"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("clarify serve starts");
    let stderr = child.stderr.take().expect("piped stderr");
    let guard = Guard(child);
    let mut lines = BufReader::new(stderr).lines();
    let port = loop {
        let line = lines
            .next()
            .expect("clarify serve printed its address")
            .expect("stderr readable");
        if let Some(rest) = line.split("http://127.0.0.1:").nth(1) {
            let digits: String = rest.chars().take_while(char::is_ascii_digit).collect();
            break digits.parse().expect("a port number");
        }
    };
    // Keep draining the server's stderr so it never blocks on a full pipe.
    std::thread::spawn(move || {
        for line in lines.map_while(Result::ok) {
            eprintln!("serve: {line}");
        }
    });
    (guard, port)
}

/// chromedriver on a free port; tried again if another process took the port first.
fn start_driver() -> (Guard, u16) {
    for _ in 0..5 {
        let port = free_port();
        let child = Command::new(CHROMEDRIVER)
            .arg(format!("--port={port}"))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("chromedriver starts");
        let mut guard = Guard(child);
        wait_for_port(port, "chromedriver");
        std::thread::sleep(Duration::from_millis(100));
        if guard.0.try_wait().ok().flatten().is_none() {
            return (guard, port);
        }
    }
    panic!("chromedriver could not keep a port");
}

/// `GET path` on the server, straight over TCP (independent of the page), as JSON.
fn api_get(port: u16, path: &str) -> (u16, Value) {
    let mut stream = TcpStream::connect((Ipv4Addr::LOCALHOST, port)).expect("server reachable");
    write!(
        stream,
        "GET {path} HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n"
    )
    .expect("request written");
    let mut raw = String::new();
    stream.read_to_string(&mut raw).expect("response read");
    let (head, body) = raw.split_once("\r\n\r\n").expect("an HTTP response");
    let status: u16 = head
        .split_whitespace()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .expect("a status code");
    let value = serde_json::from_str(body).unwrap_or_else(|e| panic!("{path}: {e}: {body}"));
    (status, value)
}

/// The served plan of episode `id`, rebuilt from `GET /api/episodes/{id}/plan`.
fn served_plan(port: u16, id: &str) -> Option<Plan> {
    let (status, v) = api_get(port, &format!("/api/episodes/{id}/plan"));
    if status != 200 {
        return None;
    }
    let trajectory: Trajectory =
        serde_json::from_value(v["trajectory"].clone()).expect("a trajectory");
    Some(Plan {
        planner: v["planner"].as_str().unwrap_or_default().to_string(),
        trajectory,
        robustness: v["robustness"].as_f64().unwrap_or(f64::INFINITY),
        stats: SolverStats::default(),
        wall_time: Duration::ZERO,
    })
}

async fn browser(driver_port: u16, profile: &Path) -> Client {
    let args = [
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--no-first-run",
        "--disable-dev-shm-usage",
        "--window-size=1400,1100",
    ]
    .iter()
    .map(|a| a.to_string())
    .chain([format!("--user-data-dir={}", profile.display())])
    .collect::<Vec<_>>();
    let caps = json!({
        "browserName": "chrome",
        "goog:chromeOptions": { "binary": CHROMIUM, "args": args },
    });
    let Value::Object(caps) = caps else {
        unreachable!("a JSON object literal")
    };
    let connector = hyper_util::client::legacy::connect::HttpConnector::new();
    ClientBuilder::new(connector)
        .capabilities(caps)
        .connect(&format!("http://127.0.0.1:{driver_port}"))
        .await
        .expect("a WebDriver session")
}

async fn js(client: &Client, script: &str) -> Value {
    client
        .execute(script, vec![])
        .await
        .unwrap_or_else(|e| panic!("script {script}: {e}"))
}

/// Waits until the page has redrawn past `renders` with no request in flight; fails on an
/// error shown in the status line.
async fn wait_render(client: &Client, renders: u64) -> Value {
    let deadline = Instant::now() + STEP_TIMEOUT;
    loop {
        let page = js(
            client,
            "const b = document.body.dataset; const s = document.getElementById('status');
             return { busy: b.busy, status: b.status || '', episode: b.episode || '',
                      renders: Number(b.renders || 0), error: s.className === 'error',
                      message: s.textContent };",
        )
        .await;
        assert!(
            !page["error"].as_bool().unwrap_or(false),
            "the page shows an error: {}",
            page["message"]
        );
        if page["busy"] == "0" && page["renders"].as_u64().unwrap_or(0) > renders {
            return page;
        }
        assert!(Instant::now() < deadline, "the page did not redraw: {page}");
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
}

async fn renders(client: &Client) -> u64 {
    js(client, "return Number(document.body.dataset.renders || 0);")
        .await
        .as_u64()
        .unwrap_or(0)
}

/// Plays one task through the page, saving a screenshot of the finished page to `shot`;
/// returns the episode id and the number of questions answered.
async fn play(client: &Client, port: u16, task: &Task, shot: &Path) -> (String, usize) {
    let scene = &task.scene.name;
    client
        .goto(&format!("http://127.0.0.1:{port}/?scene={scene}"))
        .await
        .expect("the page loads");
    let deadline = Instant::now() + STEP_TIMEOUT;
    while js(
        client,
        "return document.getElementById('scene-select').value;",
    )
    .await
        != *scene
    {
        assert!(
            Instant::now() < deadline,
            "the scene list never showed {scene}"
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    let before = renders(client).await;
    let instruction = client
        .find(Locator::Id("instruction"))
        .await
        .expect("#instruction");
    instruction
        .send_keys(&task.instruction)
        .await
        .expect("typed");
    click(client, "start-btn").await;
    let mut page = wait_render(client, before).await;
    let id = page["episode"].as_str().unwrap_or_default().to_string();
    assert!(!id.is_empty(), "no episode started: {page}");
    let mut user = simulated_user(task, 0, 0.0);
    let mut answered = 0;
    for _ in 0..MAX_STEPS {
        let before = page["renders"].as_u64().unwrap_or(0);
        match page["status"].as_str().unwrap_or_default() {
            "asking" => {
                let question = question_on_page(client).await;
                let reply = user.reply(&question);
                let field = client.find(Locator::Id("answer")).await.expect("#answer");
                // Enter in the field sends the answer, as a person would.
                field
                    .send_keys(&format!("{reply}\u{E007}"))
                    .await
                    .expect("typed");
                answered += 1;
            }
            "approval" => {
                let verdict = match served_plan(port, &id) {
                    Some(plan) => user.approves(&ScenePlan(plan)).expect("a verdict"),
                    None => false,
                };
                click(
                    client,
                    if verdict {
                        "approve-btn"
                    } else {
                        "decline-btn"
                    },
                )
                .await;
            }
            "done" => {
                let png = client.screenshot().await.expect("a screenshot");
                std::fs::write(shot, png).expect("screenshot saved");
                return (id, answered);
            }
            other => panic!("unknown page status '{other}'"),
        }
        page = wait_render(client, before).await;
    }
    panic!("the dialogue did not end within {MAX_STEPS} page steps");
}

async fn question_on_page(client: &Client) -> Question {
    let q = js(
        client,
        "const q = document.getElementById('question');
         return { text: q.textContent, attribute: q.dataset.attribute || '' };",
    )
    .await;
    Question {
        text: q["text"].as_str().unwrap_or_default().to_string(),
        attribute: q["attribute"].as_str().unwrap_or_default().to_string(),
    }
}

async fn click(client: &Client, id: &str) {
    client
        .find(Locator::Id(id))
        .await
        .unwrap_or_else(|e| panic!("#{id}: {e}"))
        .click()
        .await
        .unwrap_or_else(|e| panic!("clicking #{id}: {e}"));
}

fn screenshot_path(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"));
    std::fs::create_dir_all(dir).expect("the target's tmp folder");
    dir.join(format!("web-ui-{name}.png"))
}

/// The episode object without its SVG, for failure messages a person can read.
fn without_svg(mut ep: Value) -> Value {
    if let Some(map) = ep.as_object_mut() {
        map.remove("svg");
    }
    ep
}

/// Plays the tasks of `domain` with `seeds` in the browser, in order, until one ends in an
/// approved plan, and checks that plan against φ* with the exact semantics. BAL does not
/// converge on every task within its budget (see the README's results), so a task that ends
/// unapproved is reported and the next one tried; every episode must still be consistent
/// between the page and the API.
async fn browser_episodes(domain: Domain, seeds: &[u64]) {
    if tools_missing() {
        return;
    }
    let started = Instant::now();
    let (_server, port) = start_server();
    let (_driver, driver_port) = start_driver();
    let profile = tempfile::tempdir().expect("a browser profile folder");
    let client = browser(driver_port, profile.path()).await;
    let shot = screenshot_path(domain.name());
    for &seed in seeds {
        let task = feasible_task(domain, None, seed).expect("a plannable task");
        let (id, answered) = play(&client, port, &task, &shot).await;
        let (status, ep) = api_get(port, &format!("/api/episodes/{id}"));
        let ep = without_svg(ep);
        assert_eq!(status, 200, "{ep}");
        assert_eq!(ep["status"], "done", "{ep}");
        assert_eq!(ep["instruction"], task.instruction.as_str(), "{ep}");
        assert_eq!(
            ep["dialogue"].as_array().map(Vec::len),
            Some(answered),
            "the API's dialogue differs from the page's: {ep}"
        );
        if ep["approved"] != true {
            eprintln!(
                "{} seed {seed}: no approved plan after {answered} question(s); next task",
                domain.name()
            );
            continue;
        }
        let plan = served_plan(port, &id).expect("an approved plan");
        let rho = verify(&task.scene, &task.spec, &plan.trajectory).expect("φ* evaluates");
        assert!(
            rho >= 0.0,
            "the approved plan violates φ* = {} (robustness {rho}): {ep}",
            task.spec_text()
        );
        let png = std::fs::read(&shot).expect("the screenshot exists");
        assert!(png.starts_with(b"\x89PNG"), "the screenshot is not a PNG");
        client.close().await.expect("the browser closes");
        eprintln!(
            "{} seed {seed}: {answered} question(s), approved, robustness {rho:.3}; {:.1} s in all; screenshot {}",
            domain.name(),
            started.elapsed().as_secs_f64(),
            shot.display()
        );
        return;
    }
    panic!(
        "no {} task of seeds {seeds:?} ended in an approved plan",
        domain.name()
    );
}

#[tokio::test]
async fn a_panda_task_clarified_in_the_browser_ends_in_a_plan_that_satisfies_the_truth() {
    browser_episodes(Domain::Panda, &[15, 4, 1]).await;
}

#[tokio::test]
async fn a_city_task_clarified_in_the_browser_ends_in_a_plan_that_satisfies_the_truth() {
    browser_episodes(Domain::City, &[3, 8, 10]).await;
}
