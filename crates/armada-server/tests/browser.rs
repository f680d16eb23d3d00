//! The wizard in a real browser: headless Chromium driven through WebDriver (chromedriver)
//! against the real server. One session walks an operator's path: place two tasks on the map,
//! set a constraint, plan, and see the assignment lines and the FSAs; add a task no robot can
//! take and see its advice beside it on the map; edit a parameter and see the page say what is
//! wrong as it is typed; rehearse the plan and play it to the end; complain about a robot and a
//! waypoint by clicking them, plant a fault, see the problem found (robot, state, time) and
//! apply a repair that re-runs the rehearsal on the same seed, before and after; assemble a
//! runtime mission from a deployment point; save an FSA as a case, find it in the library and
//! rate it; open a `.feature.data` file; add a robot to the team (a bad value refused) and
//! remove one. A second session draws zones on the rehearsal map (its corners clicked, closed
//! on the first; a drawing cancelled with Escape), complains that the robots must keep out of
//! it, sees who entered it, when and in which state, applies the way round and undoes it, and
//! draws a no-fly zone. Screenshots go to the target directory's test scratch space
//! (`CARGO_TARGET_TMPDIR`), never into the repository.
//!
//! Without Chromium and chromedriver the test says it is skipped; with `CI` set it must run.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::print_stderr)] // tests fail loudly by design

mod support;

use serde_json::json;
use std::time::Duration;
use support::Server;
use support::webdriver::{Driver, browser_or_skip};

fn count(d: &Driver, css: &str) -> u64 {
    d.exec("return document.querySelectorAll(arguments[0]).length;", json!([css])).as_u64().unwrap_or(0)
}

fn wait_count(d: &Driver, css: &str, n: u64) {
    d.wait_until(&format!("{n} of {css}"), Duration::from_secs(30), || (count(d, css) == n).then_some(()));
}

fn place_task(d: &Driver, task: &str, dx: i64, dy: i64) {
    d.click(&format!("#task-palette button[data-task=\"{task}\"]"));
    d.click_at("#pre-map-svg", dx, dy);
    d.find("#task-done");
}

fn save_screenshot(d: &Driver, name: &str) -> std::path::PathBuf {
    let png = d.screenshot();
    assert!(png.starts_with(b"\x89PNG"), "a screenshot is a PNG");
    let path = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    std::fs::write(&path, png).unwrap();
    eprintln!("screenshot: {}", path.display());
    path
}

#[test]
fn an_operator_plans_inspects_rehearses_repairs_and_assembles_in_the_browser() {
    let Some((chromium, chromedriver)) = browser_or_skip("the browser test") else { return };
    let server = Server::start();
    let d = Driver::start(&chromium, &chromedriver, 1400, 1000);
    d.goto(&server.url("/"));
    d.wait_for("the wizard to start", "return document.body.dataset.ready === 'true';");
    assert!(d.text("#status").contains("the example team of 8 robots"), "{}", d.text("#status"));

    // Two tasks on the map, one with a hard constraint.
    place_task(&d, "InterceptTask", -150, -100);
    d.choose("#feature-ENVIRONMENT", "1"); // SURFACE
    d.click("#constraint-ENVIRONMENT");
    d.click("#task-done");
    place_task(&d, "InspectTask", -40, 120);
    d.choose("#feature-CAMERA", "0"); // True
    d.click("#constraint-CAMERA");
    d.click("#task-done");
    wait_count(&d, "#pre-map-svg .task", 2);

    // Plan: a line robot -> task for each, with its bid, and each robot's FSA.
    d.click("#plan-button");
    wait_count(&d, "#pre-map-svg .assignment", 2);
    let labels = d.exec(
        "return [...document.querySelectorAll('#pre-map-svg .assignment-label')].map(e => e.textContent);",
        json!([]),
    );
    assert!(labels.as_array().unwrap().iter().all(|l| l.as_str().unwrap().contains(" 0.")), "{labels}");
    assert!(count(&d, "#pre-results svg.fsa .state") >= 2, "the FSAs are drawn");
    assert!(
        d.text("#pre-results .verdict").starts_with("Every task has a robot"),
        "{}",
        d.text("#pre-results .verdict")
    );
    save_screenshot(&d, "armada-wizard-plan.png");

    // A task no robot can take: an airborne, stealthy radar imaging; its advice sits beside it.
    place_task(&d, "SARTask", 120, -160);
    d.choose("#feature-ENVIRONMENT", "0"); // AIR
    d.click("#constraint-ENVIRONMENT");
    d.choose("#feature-MISSION_STEALTHINESS", "0"); // STEALTHY
    d.click("#constraint-MISSION_STEALTHINESS");
    d.choose("#feature-SAR", "0"); // True
    d.click("#constraint-SAR");
    d.click("#task-done");
    d.click("#plan-button");
    wait_count(&d, "#pre-map-svg .advice", 1);
    let advice = d.text("#pre-map-svg .advice");
    assert!(advice.contains("No robot for task 3 SARTask") && advice.contains("Fix:"), "{advice}");
    assert!(d.text("#pre-results .verdict").starts_with("Not every task has a robot"));
    save_screenshot(&d, "armada-wizard-failure.png");

    // Drop it and plan again.
    d.click("#pre-map-svg .task[data-task=\"3\"]");
    d.click("#task-delete");
    d.click("#plan-button");
    d.wait_for(
        "the new plan",
        "return document.querySelector('#pre-results .verdict').textContent.startsWith('Every task has a robot');",
    );
    wait_count(&d, "#pre-map-svg .advice", 0);
    wait_count(&d, "#pre-map-svg .assignment", 2);

    // Inspect and modify: a bad value is flagged as it is typed, and the fix clears it.
    d.click("#tabs button[data-tab=\"inspect\"]");
    d.wait_for(
        "the plan to validate",
        "const s = document.querySelector('#diag-summary'); return s && s.textContent.startsWith('valid');",
    );
    d.type_into("#fsa-editor input[data-type=\"number\"]", "fast");
    d.wait_for(
        "the bad value to be flagged",
        "const s = document.querySelector('#diag-summary'); return s && s.textContent.includes('error') && document.querySelector('#fsa-editor input.invalid');",
    );
    d.type_into("#fsa-editor input[data-type=\"number\"]", "5");
    d.wait_for(
        "the fix to clear it",
        "const s = document.querySelector('#diag-summary'); return s && s.textContent.startsWith('valid');",
    );

    // Rehearse the plan and play it to the end.
    d.click("#tabs button[data-tab=\"rehearse\"]");
    d.click("#simulate-button");
    d.wait_for("the rehearsal", "return document.querySelector('#playback-state').textContent === 'ready';");
    d.choose("#sim-speed", "1000");
    d.click("#play-button");
    d.wait_for(
        "the playback to end",
        "return document.querySelector('#playback-state').textContent === 'ended';",
    );
    let clock = d.text("#sim-clock");
    let parts: Vec<&str> = clock.trim_start_matches("t = ").split(" s / ").collect();
    assert_eq!(parts[0], parts[1].trim_end_matches(" s"), "the clock stands at the end: {clock}");
    assert!(count(&d, "#sim-map-svg .robot") >= 8, "the robots are drawn");
    assert!(d.text("#metrics-verdict").starts_with("success"), "{}", d.text("#metrics-verdict"));
    save_screenshot(&d, "armada-wizard-rehearsal.png");

    // Repair: the clean rehearsal shows no problem; the operator complains about a robot by
    // clicking it, and repairs for it are proposed.
    d.wait_for(
        "the repair verdict",
        "const v = document.querySelector('#repair-verdict'); return v && v.textContent.startsWith('No problems');",
    );
    d.click("#sim-map-svg .robot[data-robot=\"uav2\"]");
    d.click("#complain-robot");
    d.wait_for(
        "the complaint's repairs",
        "return [...document.querySelectorAll('#problems .problem')].some(p => p.textContent.includes('the operator says: uav2 does the wrong thing') && p.querySelector('.apply-repair'));",
    );
    // ... and about a point: uav2's waypoint, clicked on the map, is wrong.
    assert!(count(&d, "#sim-map-svg .waypoint") >= 2, "the plan's waypoints are drawn");
    // At the start (the timeline scrubbed back), no robot stands on the waypoint farthest from
    // where uav2 starts.
    d.exec(
        "const t = document.querySelector('#timeline'); t.value = 0; t.dispatchEvent(new Event('input', {bubbles: true}));",
        json!([]),
    );
    let far = d.exec(
        "const w = [...document.querySelectorAll('#sim-map-svg .waypoint[data-robot=\"uav2\"]')]; w.sort((a, b) => Math.hypot(b.dataset.x - 120, b.dataset.y - 90) - Math.hypot(a.dataset.x - 120, a.dataset.y - 90)); return w[0].dataset.x;",
        json!([]),
    );
    d.click(&format!("#sim-map-svg .waypoint[data-robot=\"uav2\"][data-x=\"{}\"]", far.as_str().unwrap()));
    d.wait_for(
        "the point dialog",
        "const s = document.querySelector('#complain-point-robot'); return s && s.value === 'uav2';",
    );
    d.click("#complain-point");
    d.wait_for(
        "the point complaint",
        "return [...document.querySelectorAll('#problems .problem')].some(p => p.textContent.includes('the operator says:') && p.textContent.includes('waypoint near'));",
    );
    assert_eq!(count(&d, "#complaints .complaint"), 2);
    // A fault planted before the run: the interceptor's drive fails at 5 s. The problem is
    // found with its robot, state and time, and the top repair that fixes it is applied: the
    // rehearsal runs again on the same seed and shows before and after.
    d.click("#fault-add");
    d.choose("#faults .fault select[aria-label=\"robot\"]", "usv1");
    d.choose("#faults .fault select[aria-label=\"fault\"]", "drive");
    d.choose("#faults .fault input[aria-label=\"seconds\"]", "5");
    d.click("#simulate-button");
    let fix = d.wait_for(
        "the problem and a repair that fixes it",
        "const p = [...document.querySelectorAll('#problems .problem')].find(p => p.textContent.includes('was not done')); if (!p) return null; const r = [...p.querySelectorAll('.repair')].find(r => r.querySelector('.fixes')); return r ? [p.querySelector('.where').textContent, r.dataset.repair] : null;",
    );
    let place = fix[0].as_str().unwrap();
    assert!(place.starts_with("robot usv1 \u{b7} state ") && place.ends_with(" s"), "{place}");
    assert!(count(&d, "#sim-map-svg .problem-mark") >= 1, "the problems are marked on the map");
    save_screenshot(&d, "armada-wizard-problems.png");
    d.click(&format!("#problems .apply-repair[data-repair=\"{}\"]", fix[1].as_str().unwrap()));
    d.wait_for("the repair applied", "return document.querySelector('#repair-applied');");
    d.wait_for("the re-run", "return document.querySelector('#playback-state').textContent === 'ready';");
    let compare = d.text("#repair-applied table");
    assert!(compare.contains("outcomefailuresuccess"), "before and after: {compare}");
    d.click("#play-button");
    d.wait_for(
        "the repaired playback to end",
        "return document.querySelector('#playback-state').textContent === 'ended';",
    );
    assert!(d.text("#metrics-verdict").starts_with("success"), "{}", d.text("#metrics-verdict"));
    save_screenshot(&d, "armada-wizard-repair.png");
    // Undo: the plan as it was, rehearsed again, fails as before.
    d.click("#repair-undo");
    d.wait_for(
        "the plan as it was",
        "const v = document.querySelector('#metrics-verdict'); return document.querySelector('#playback-state').textContent === 'ready' && v && v.textContent.startsWith('failure');",
    );
    // The undo ends after the re-run's repairs are found (slow on a loaded machine); its status
    // comes last, and would otherwise overwrite the next step's.
    d.wait_for(
        "the undo to end",
        "return document.querySelector('#status').textContent.startsWith('the repair is undone');",
    );

    // The runtime wizard: a deployment point for a patrol boat, assembled into leader and bidder FSAs.
    d.click("#tabs button[data-tab=\"runtime\"]");
    d.click("#mission-types input[value=\"intercept\"]");
    d.click_at("#rt-map-svg", -100, 0);
    d.click(".deploy-robot[data-robot=\"usv1\"]");
    d.click("#deploy-ok");
    wait_count(&d, "#rt-map-svg .deploy-point", 1);
    d.click("#assemble-button");
    d.wait_for(
        "the leader and bidder FSAs",
        "return document.querySelectorAll('#rt-results svg.fsa').length === 2;",
    );
    assert!(
        d.text("#rt-results .verdict").contains("leader leader, 1 bidder"),
        "{}",
        d.text("#rt-results .verdict")
    );

    // The case library: the runtime plan's bidder FSA of usv1 saved as a new case, found by a
    // search, viewed with its FSA, and rated.
    d.click("#tabs button[data-tab=\"inspect\"]");
    d.click("#fsa-list button[data-fsa=\"robot:usv1\"]");
    d.click("#save-case");
    d.type_into("#case-id", "browser-test-case");
    d.click("#case-save");
    d.wait_for(
        "the case saved",
        "return document.querySelector('#status').textContent.startsWith('saved case browser-test-case');",
    );
    d.click("#tabs button[data-tab=\"cases\"]");
    d.type_into("#case-search", "browser-test");
    wait_count(&d, "#case-list tr[data-case]", 1);
    d.click("#case-list tr[data-case=\"browser-test-case\"]");
    d.wait_for("the case's FSA", "return document.querySelectorAll('#case-view svg.fsa .state').length > 0;");
    d.click("#rate-good");
    d.wait_for(
        "the rating",
        "return document.querySelector('#status').textContent.startsWith('rated browser-test-case good');",
    );

    save_screenshot(&d, "armada-wizard-cases.png");

    // Opening a file: the shore patrol's .feature.data with a no-fly zone across uav1's way to
    // its radar imaging puts its seven tasks and the zone on the map. Planned and rehearsed,
    // uav1 (and uav2) are seen entering the zone; the top repair of uav1's entry (a way round)
    // fixes it.
    let patrol = support::example("shore-patrol.feature.data");
    let with_zone = patrol.replacen(
        "\ntask ",
        "\nglobal-feature 4 0.00 1 4 \"NoFlyZone\"\noption 0 \"40 300 260 300 260 420 40 420\"\ntask ",
        1,
    );
    assert_ne!(with_zone, patrol);
    let file = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("shore-patrol-zone.feature.data");
    std::fs::write(&file, with_zone).unwrap();
    d.choose_file("#file-input", &file);
    wait_count(&d, "#pre-map-svg .task", 7);
    assert_eq!(count(&d, "#pre-map-svg .zone"), 1, "the zone is drawn");
    d.click("#plan-button");
    d.wait_for(
        "the shore patrol's plan",
        "const v = document.querySelector('#pre-results .verdict'); return v && v.textContent.startsWith('Every task has a robot');",
    );
    d.click("#tabs button[data-tab=\"rehearse\"]");
    d.click("#simulate-button");
    let fix = d.wait_for(
        "the zone entered and its repair",
        "const p = [...document.querySelectorAll('#problems .problem')].find(p => p.textContent.includes('uav1 entered no-fly zone 1')); if (!p) return null; const r = p.querySelector('.repair'); return r && r.querySelector('.fixes') ? [p.textContent, r.dataset.repair] : null;",
    );
    assert!(fix[0].as_str().unwrap().contains("uav1"), "{}", fix[0]);
    assert_eq!(count(&d, "#sim-map-svg .zone"), 1, "the zone is drawn on the rehearsal");
    d.click(&format!("#problems .apply-repair[data-repair=\"{}\"]", fix[1].as_str().unwrap()));
    d.wait_for("the way round applied", "return document.querySelector('#repair-applied');");
    d.wait_for(
        "uav1 no longer in the zone",
        "return document.querySelector('#playback-state').textContent === 'ready' && document.querySelector('#repair-verdict') && ![...document.querySelectorAll('#problems .problem')].some(p => p.textContent.includes('uav1 entered no-fly zone'));",
    );
    save_screenshot(&d, "armada-wizard-zone.png");
    d.click("#tabs button[data-tab=\"premission\"]");

    // The team panel: a robot added (a bad fuel is refused, saying why), then one removed.
    d.click("#pre-team .add-robot");
    d.type_into("#robot-id", "usv9");
    d.type_into("#robot-fuel", "1.5");
    d.click("#robot-save");
    d.wait_for(
        "the refusal",
        "const e = document.querySelector('#dialog-error'); return e && e.textContent.includes('fuel');",
    );
    d.type_into("#robot-fuel", "0.5");
    d.click("#robot-save");
    wait_count(&d, "#pre-team .robot-row", 9);
    d.click("#pre-team .robot-row[data-robot=\"ugv2\"] button[title=\"remove\"]");
    wait_count(&d, "#pre-team .robot-row", 8);
    assert_eq!(count(&d, "#pre-team .robot-row[data-robot=\"usv9\"]"), 1);

    let errors = d.exec("return window.__armadaErrors;", json!([]));
    assert_eq!(errors, json!([]), "the page's scripts raised no error");
}

/// Clicks the rehearsal map at a point in map units (WebDriver's offsets are from the centre of
/// the element's part in view).
fn click_sim_map(d: &Driver, p: [f64; 2]) {
    let off = d.exec(
        "const svg = document.querySelector('#sim-map-svg'); const [sx, sy] = views.sim.at(arguments[0]); \
         const pt = svg.createSVGPoint(); pt.x = sx; pt.y = sy; const q = pt.matrixTransform(svg.getScreenCTM()); \
         const r = svg.getClientRects()[0]; const l = Math.max(r.left, 0), t = Math.max(r.top, 0); \
         const rr = Math.min(r.right, innerWidth), b = Math.min(r.bottom, innerHeight); \
         return [Math.round(q.x - (l + rr) / 2), Math.round(q.y - (t + b) / 2)];",
        json!([p]),
    );
    d.click_at("#sim-map-svg", off[0].as_i64().unwrap(), off[1].as_i64().unwrap());
}

fn draw_zone(d: &Driver, corners: &[[f64; 2]]) {
    d.click("#zone-draw");
    for (k, c) in corners.iter().enumerate() {
        click_sim_map(d, *c);
        wait_count(d, "#sim-map-svg .zone-draft circle", k as u64 + 1);
    }
    assert_eq!(count(d, "#sim-map-svg .zone-draft polygon"), 1, "the polygon shows while it is drawn");
    // Closed by clicking its first corner.
    click_sim_map(d, corners[0]);
    d.find("#zone-kind");
}

#[test]
fn an_operator_draws_a_zone_on_the_rehearsal_and_repairs_what_enters_it() {
    let Some((chromium, chromedriver)) = browser_or_skip("the zone browser test") else { return };
    let server = Server::start();
    let d = Driver::start(&chromium, &chromedriver, 1400, 1000);
    d.goto(&server.url("/"));
    d.wait_for("the wizard to start", "return document.body.dataset.ready === 'true';");
    let patrol = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("shore-patrol.feature.data");
    std::fs::write(&patrol, support::example("shore-patrol.feature.data")).unwrap();
    d.choose_file("#file-input", &patrol);
    wait_count(&d, "#pre-map-svg .task", 7);
    d.click("#plan-button");
    d.wait_for(
        "the shore patrol's plan",
        "const v = document.querySelector('#pre-results .verdict'); return v && v.textContent.startsWith('Every task has a robot');",
    );
    d.click("#tabs button[data-tab=\"rehearse\"]");
    d.click("#simulate-button");
    d.wait_for(
        "the clean rehearsal",
        "const v = document.querySelector('#repair-verdict'); return v && v.textContent.startsWith('No problems');",
    );

    // A drawing cancelled with Escape leaves nothing behind.
    d.click("#zone-draw");
    click_sim_map(&d, [500.0, 500.0]);
    click_sim_map(&d, [560.0, 500.0]);
    wait_count(&d, "#sim-map-svg .zone-draft circle", 2);
    d.exec(
        "document.dispatchEvent(new KeyboardEvent('keydown', { key: 'Escape', bubbles: true }));",
        json!([]),
    );
    wait_count(&d, "#sim-map-svg .zone-draft", 0);
    assert_eq!(count(&d, "#complaints .complaint"), 0);
    let shown = d.exec(
        "return ['#zone-draw', '#zone-close', '#zone-cancel'].map(b => document.querySelector(b).offsetParent !== null);",
        json!([]),
    );
    assert_eq!(shown, json!([true, false, false]), "only Draw a zone shows when not drawing");

    // A box across uav1's way to its radar imaging, forbidden to every robot.
    let corners = [[40.0, 300.0], [260.0, 300.0], [260.0, 420.0], [40.0, 420.0]];
    draw_zone(&d, &corners);
    let kinds =
        d.exec("return [...document.querySelectorAll('#zone-kind option')].map(o => o.value);", json!([]));
    assert_eq!(kinds, json!(["forbidden", "no_fly", "no_comm"]));
    d.choose("#zone-kind", "forbidden");
    d.click("#zone-submit");
    let entered = d.wait_for(
        "uav1 seen entering the zone, and a repair that fixes it",
        "const p = [...document.querySelectorAll('#problems .problem')].find(p => p.textContent.includes('uav1 entered forbidden zone 1')); if (!p) return null; const r = [...p.querySelectorAll('.repair')].find(r => r.querySelector('.fixes')); return r ? [p.querySelector('.where').textContent, r.dataset.repair, document.querySelector('#complaints .complaint[data-zone=\"forbidden-1\"]').textContent] : null;",
    );
    let place = entered[0].as_str().unwrap();
    assert!(place.starts_with("robot uav1 \u{b7} state ") && place.ends_with(" s"), "{place}");
    let listed = entered[2].as_str().unwrap();
    assert!(listed.contains("forbidden zone 1") && listed.contains("entered by uav1 at "), "{listed}");
    assert_eq!(count(&d, "#sim-map-svg .drawn-zone"), 1, "the zone is drawn on the map");
    save_screenshot(&d, "armada-wizard-drawn-zone.png");

    // The way round applied: the re-run keeps the zone, and uav1 keeps out of it.
    d.click(&format!("#problems .apply-repair[data-repair=\"{}\"]", entered[1].as_str().unwrap()));
    d.wait_for("the repair applied", "return document.querySelector('#repair-applied');");
    d.wait_for(
        "uav1 out of the zone",
        "const v = document.querySelector('#repair-verdict'); return document.querySelector('#playback-state').textContent === 'ready' && v && document.querySelector('#complaints .complaint[data-zone=\"forbidden-1\"]') && ![...document.querySelectorAll('#problems .problem')].some(p => p.textContent.includes('uav1 entered forbidden zone'));",
    );
    assert_eq!(count(&d, "#sim-map-svg .drawn-zone"), 1, "the zone stays after the repair");
    save_screenshot(&d, "armada-wizard-drawn-zone-repaired.png");
    // Undo: the plan as it was, and uav1 in the zone again.
    d.click("#repair-undo");
    d.wait_for(
        "uav1 in the zone again",
        "return document.querySelector('#playback-state').textContent === 'ready' && [...document.querySelectorAll('#problems .problem')].some(p => p.textContent.includes('uav1 entered forbidden zone 1'));",
    );

    // The same box as a no-fly zone: only aircraft must keep out, and the request carries it.
    draw_zone(&d, &corners);
    d.choose("#zone-kind", "no_fly");
    d.click("#zone-submit");
    d.wait_for(
        "the no-fly zone entered",
        "return [...document.querySelectorAll('#problems .problem')].some(p => p.textContent.includes('uav1 entered no-fly zone 1')) && document.querySelector('#complaints .complaint[data-zone=\"no_fly-1\"]');",
    );
    assert_eq!(count(&d, "#sim-map-svg .drawn-zone"), 2);
    // Withdrawn, it goes from the map and the problems.
    d.click("#complaints .complaint[data-zone=\"no_fly-1\"] button");
    d.wait_for(
        "the no-fly zone withdrawn",
        "return document.querySelector('#repair-verdict') && ![...document.querySelectorAll('#problems .problem')].some(p => p.textContent.includes('no-fly zone'));",
    );
    assert_eq!(count(&d, "#sim-map-svg .drawn-zone"), 1);

    let errors = d.exec("return window.__armadaErrors;", json!([]));
    assert_eq!(errors, json!([]), "the page's scripts raised no error");
}
