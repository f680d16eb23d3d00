// armada's page: the wizard. Pre-mission (the paper's Fig. 7: tasks placed on the map with
// their constraints, global parameters, the team; "Plan" draws the allocation and the FSAs),
// runtime (Fig. 10: the mission type, deployment points and their robots; "Assemble" shows the
// leader and bidder FSAs), inspect and modify (an FSA's states, triggers and parameters,
// validated by the server as you type; save and download), rehearse (the simulator on the
// server, played back on the map; what went wrong, the operator's complaints made by clicking
// the rehearsal or drawing a zone on it, ranked repairs, and a repair applied and rehearsed
// again), and the case library. Every decision is the server's: the
// page only gathers what the operator says and shows what comes back.
'use strict';

const S = {
  vocab: null, cat: null, maps: {}, worlds: [],
  team: { robot: [] },
  request: null, preMap: 'shore', armed: null, plan: null,
  runtime: { missionType: null, deploy: [] },
  doc: null, sel: null, diagnostics: [],
  faults: [], rehearsal: null, play: { t: 0, playing: false, last: 0, index: -1 },
  complaints: [], repair: null, beforeRepair: null, zoneDraw: null,
  caseSel: null,
};
const $ = (id) => document.getElementById(id);
const views = {};

// ---------------------------------------------------------------- status and dialogs

function status(msg, isError) {
  const s = $('status');
  s.textContent = msg;
  s.title = msg;
  s.classList.toggle('error', !!isError);
}

function guarded(fn) {
  return async (...args) => {
    try { await fn(...args); } catch (e) { status(e.message, true); console.warn(e); }
  };
}

function openDialog(title, body, buttons) {
  const d = $('dialog');
  const err = el('div', { class: 'error', id: 'dialog-error' });
  d.replaceChildren(el('h3', {}, title), body, err, el('div', { class: 'buttons' }, buttons));
  $('dialog-backdrop').hidden = false;
  return err;
}

function closeDialog() {
  $('dialog-backdrop').hidden = true;
  $('dialog').replaceChildren();
  // A zone drawn on the rehearsal shows until its dialog closes (as a complaint, or not at all).
  if (views.sim && !S.zoneDraw) views.sim.clear('draw');
}

// ---------------------------------------------------------------- the request and globals

const SLIDERS = { slider1: [0.1, 1, 0.05], slider10: [1, 10, 0.5], slider100: [1, 100, 1] };

function newRequest(mapName) {
  const globals = S.vocab.global.filter((g) => SLIDERS[g.type]).map((g) => ({
    id: g.id, name: g.name, value: { type: 'slider', scale: g.type, value: Number(g.default ?? SLIDERS[g.type][0]) },
  }));
  return { kind: 'request', version: 1, overlay: S.maps[mapName].overlay, cnp: 'premission', globals, tasks: [] };
}

function globalValue(name) {
  const g = (S.request.globals || []).find((f) => f.name === name);
  return g && g.value && typeof g.value.value === 'number' ? g.value.value : null;
}

function setGlobal(spec, value) {
  S.request.globals = S.request.globals || [];
  let g = S.request.globals.find((f) => f.name === spec.name);
  if (!g) {
    g = { id: spec.id, name: spec.name, value: { type: 'slider', scale: spec.type, value } };
    S.request.globals.push(g);
  }
  g.value = { type: 'slider', scale: spec.type, value };
}

function renderGlobals(box) {
  box.replaceChildren();
  for (const spec of S.vocab.global.filter((g) => SLIDERS[g.type])) {
    const [min, max, step] = SLIDERS[spec.type];
    const v = globalValue(spec.name) ?? Number(spec.default ?? min);
    const out = el('output', {}, fmt(v));
    const input = el('input', {
      type: 'range', min, max, step, value: v, 'aria-label': spec.name, dataset: { global: spec.name },
      oninput: (e) => {
        const x = Number(e.target.value);
        setGlobal(spec, x);
        out.textContent = fmt(x);
        for (const other of document.querySelectorAll(`input[data-global="${spec.name}"]`)) {
          if (other !== e.target) { other.value = x; other.nextElementSibling.textContent = fmt(x); }
        }
      },
    });
    box.append(el('div', { class: 'slider', title: spec.description },
      el('span', { class: 'name' }, spec.name), input, out));
  }
}

// The globals as the runtime design takes them (the catalogue's names and types).
function runtimeGlobals() {
  const out = {};
  for (const spec of S.vocab.global.filter((g) => SLIDERS[g.type])) {
    const v = globalValue(spec.name);
    const cat = S.cat.globals.find((g) => g.name === spec.name);
    if (v === null || !cat) continue;
    out[spec.name] = cat.type === 'integer' ? Math.round(v) : v;
  }
  return out;
}

// ---------------------------------------------------------------- the team

const SENSORS = ['EO_IR', 'EO_ESM', 'SAR', 'MAD', 'SONAR', 'RADAR', 'CAMERA', 'LIDAR', 'AIS'];
const VEHICLES = ['UAV', 'USV', 'UUV', 'UGV'];

function robotIndex(id) { return S.team.robot.findIndex((r) => r.id === id); }
function robotColour(id) {
  const i = robotIndex(id);
  return colourOf(i < 0 ? S.team.robot.length + [...id].reduce((a, c) => a + c.charCodeAt(0), 0) : i);
}

function renderTeam() {
  for (const box of [$('pre-team'), $('rt-team')]) {
    box.replaceChildren();
    for (const r of S.team.robot) {
      const meta = [r.vehicle, `at ${fmt(r.position[0], 0)}, ${fmt(r.position[1], 0)}`,
        (r.sensors || []).join(' '), r.stealthy ? 'stealthy' : '', r.leader ? 'leader' : '',
        r.fuel !== undefined && r.fuel !== 1 ? `fuel ${fmt(r.fuel)}` : ''].filter(Boolean).join(' \u00b7 ');
      box.append(el('div', { class: 'robot-row', dataset: { robot: r.id } },
        el('span', { class: 'swatch', style: `background:${robotColour(r.id)}` }),
        el('div', {}, el('b', {}, r.id), el('div', { class: 'meta' }, meta)),
        el('button', { class: 'small', title: 'edit', onclick: () => robotDialog(r) }, '\u270e'),
        el('button', { class: 'small', title: 'remove', onclick: guarded(() => removeRobot(r.id)) }, '\u2715')));
    }
    box.append(el('button', { class: 'small add-robot', onclick: () => robotDialog(null) }, 'Add a robot'));
  }
}

async function setTeam(team) {
  const checked = await Api.post('/api/team', { team });
  S.team = checked.team;
  renderTeam();
  drawPremissionMap();
  drawRuntimeMap();
}

async function removeRobot(id) {
  await setTeam({ robot: S.team.robot.filter((r) => r.id !== id) });
  for (const p of S.runtime.deploy) p.robots = p.robots.filter((r) => r !== id);
  drawRuntimeMap();
  status(`removed ${id}`);
}

function robotDialog(robot, draft) {
  const r = draft || JSON.parse(JSON.stringify(robot || {
    id: `robot${S.team.robot.length + 1}`, vehicle: 'USV', position: [100, 100], sensors: [],
  }));
  const original = robot ? robot.id : null;
  const f = (name, input) => [el('label', { for: `robot-${name}` }, name), input, el('span')];
  const id = el('input', { id: 'robot-id', value: r.id });
  const vehicle = el('select', { id: 'robot-vehicle' }, VEHICLES.map((v) => el('option', { value: v, selected: v === r.vehicle }, v)));
  const x = el('input', { id: 'robot-x', type: 'number', step: 'any', value: r.position[0] });
  const y = el('input', { id: 'robot-y', type: 'number', step: 'any', value: r.position[1] });
  const speed = el('input', { id: 'robot-max_speed', type: 'number', step: 'any', min: 0, value: r.max_speed ?? '', placeholder: 'vehicle default' });
  const fuel = el('input', { id: 'robot-fuel', type: 'number', step: 0.05, min: 0, max: 1, value: r.fuel ?? 1 });
  const comms = el('input', { id: 'robot-comms_range', type: 'number', step: 'any', min: 0, value: r.comms_range ?? '', placeholder: 'everywhere' });
  const payloads = el('input', { id: 'robot-payloads', value: (r.payloads || []).join(', '), placeholder: 'EOD_KIT, NEUTRALIZER' });
  const stealthy = el('input', { id: 'robot-stealthy', type: 'checkbox', checked: !!r.stealthy });
  const leader = el('input', { id: 'robot-leader', type: 'checkbox', checked: !!r.leader });
  const sensors = el('div', {}, SENSORS.map((s) => el('label', {},
    el('input', { type: 'checkbox', value: s, checked: (r.sensors || []).includes(s), class: 'robot-sensor' }), s)));
  const gather = () => {
    const out = { id: id.value.trim(), vehicle: vehicle.value, position: [Number(x.value), Number(y.value)] };
    if (speed.value !== '') out.max_speed = Number(speed.value);
    const ss = [...sensors.querySelectorAll('input:checked')].map((i) => i.value);
    if (ss.length) out.sensors = ss;
    if (stealthy.checked) out.stealthy = true;
    if (fuel.value !== '' && Number(fuel.value) !== 1) out.fuel = Number(fuel.value);
    if (comms.value !== '') out.comms_range = Number(comms.value);
    const ps = payloads.value.split(',').map((p) => p.trim()).filter(Boolean);
    if (ps.length) out.payloads = ps;
    if (leader.checked) out.leader = true;
    for (const k of ['fuel_efficiency', 'available']) if (r[k] !== undefined) out[k] = r[k];
    return out;
  };
  const pick = el('button', {
    class: 'small', title: 'click the map where the robot is',
    onclick: () => {
      const d = gather();
      closeDialog();
      status('click the map where the robot is');
      S.pick = (pt) => { d.position = pt; S.pick = null; robotDialog(robot, d); };
    },
  }, 'pick on map');
  const body = el('div', { class: 'form-grid' },
    f('id', id), f('vehicle', vehicle),
    [el('label', {}, 'position'), el('span', {}, x, y), pick],
    f('max_speed', speed), f('fuel', fuel), f('comms_range', comms), f('payloads', payloads),
    f('stealthy', stealthy), f('leader', leader), [el('label', {}, 'sensors'), sensors, el('span')]);
  const err = openDialog(robot ? `Robot ${robot.id}` : 'A new robot', body, [
    el('button', { onclick: closeDialog }, 'Cancel'),
    el('button', {
      class: 'primary', id: 'robot-save',
      onclick: async () => {
        const cand = gather();
        const robots = S.team.robot.map((o) => (o.id === original ? cand : o));
        if (original === null) robots.push(cand);
        try {
          await setTeam({ robot: robots });
          if (original !== null && original !== cand.id) {
            for (const p of S.runtime.deploy) p.robots = p.robots.map((x2) => (x2 === original ? cand.id : x2));
          }
          closeDialog();
          status(`robot ${cand.id} saved`);
        } catch (e) { err.textContent = e.message; }
      },
    }, 'Save'),
  ]);
}

// ---------------------------------------------------------------- pre-mission wizard

function taskLabel(name) { return name.replace(/Task$/, ''); }

function setupPremission() {
  const palette = $('task-palette');
  for (const t of S.vocab.task) {
    palette.append(el('button', {
      title: t.description, dataset: { task: t.name },
      onclick: (e) => {
        S.armed = S.armed === t.name ? null : t.name;
        for (const b of palette.querySelectorAll('button')) b.classList.toggle('armed', b.dataset.task === S.armed);
        status(S.armed ? `click the map where the ${taskLabel(t.name)} task is` : '');
        e.stopPropagation();
      },
    }, taskLabel(t.name)));
  }
  const sel = $('pre-map');
  for (const name of Object.keys(S.maps)) sel.append(el('option', { value: name }, name));
  sel.addEventListener('change', () => {
    S.preMap = sel.value;
    S.request.overlay = S.maps[sel.value].overlay;
    S.plan = null;
    drawPremissionMap();
  });
  views.pre = new MapView($('pre-map-svg'));
  views.pre.onclick = (pt) => {
    if (S.pick) { S.pick(pt); return; }
    if (!S.armed) { status('pick a task type on the left first, then click the map'); return; }
    const id = Math.max(0, ...S.request.tasks.map((t) => t.id)) + 1;
    const task = { id, name: S.armed, location: pt };
    S.request.tasks.push(task);
    S.armed = null;
    for (const b of $('task-palette').querySelectorAll('button')) b.classList.remove('armed');
    drawPremissionMap();
    taskDialog(task);
  };
  $('plan-button').addEventListener('click', guarded(plan));
  $('request-clear').addEventListener('click', () => { S.request.tasks = []; S.plan = null; drawPremissionMap(); $('pre-results').replaceChildren(); });
  $('request-download').addEventListener('click', guarded(async () => {
    const out = await Api.post('/api/export', { document: S.request, format: 'feature-data' });
    download(out.filename, out.text, out.media_type);
  }));
}

function featureIn(list, name) { return (list || []).find((f) => f.name === name); }

function setTaskFeature(task, spec, value, hard) {
  task.features = (task.features || []).filter((f) => f.name !== spec.name);
  let cs = (task.constraints || []).filter((f) => f.name !== spec.name);
  if (value !== null) {
    const feature = { id: spec.id, name: spec.name, value };
    task.features.push(feature);
    if (hard) cs.push(JSON.parse(JSON.stringify(feature)));
  }
  if (!task.features.length) delete task.features;
  if (cs.length) task.constraints = cs; else delete task.constraints;
}

function describeValue(v) {
  if (!v) return '';
  if (v.type === 'toggle') return v.options[v.selected];
  if (v.type === 'slider') return fmt(v.value);
  if (v.type === 'strings') return v.values.join(', ');
  return v.type;
}

function taskDialog(task) {
  const typeSel = el('select', { id: 'task-type' }, S.vocab.task.map((t) => el('option', { value: t.name, selected: t.name === task.name }, t.name)));
  typeSel.addEventListener('change', () => { task.name = typeSel.value; });
  const x = el('input', { id: 'task-x', type: 'number', step: 'any', value: task.location ? task.location[0] : '' });
  const y = el('input', { id: 'task-y', type: 'number', step: 'any', value: task.location ? task.location[1] : '' });
  const moved = () => { task.location = [Number(x.value), Number(y.value)]; };
  x.addEventListener('change', moved);
  y.addEventListener('change', moved);
  const rows = [];
  for (const spec of S.vocab.task_feature) {
    if (spec.type !== 'toggle' && spec.type !== 'strings') continue;
    const f = featureIn(task.features, spec.name) || featureIn(task.constraints, spec.name);
    const hard = el('input', { type: 'checkbox', id: `constraint-${spec.name}`, checked: !!featureIn(task.constraints, spec.name), disabled: !spec.constraint || !f, title: 'a hard constraint: a robot that does not meet it refuses the task' });
    let input;
    const apply = () => {
      let value = null;
      if (spec.type === 'toggle' && input.value !== '') value = { type: 'toggle', options: spec.options, selected: Number(input.value) };
      if (spec.type === 'strings' && input.value.trim() !== '') value = { type: 'strings', values: [input.value.trim()], selected: 0 };
      hard.disabled = !spec.constraint || value === null;
      if (value === null) hard.checked = false;
      setTaskFeature(task, spec, value, hard.checked);
    };
    if (spec.type === 'toggle') {
      const chosen = f && f.value.type === 'toggle' ? f.value.options[f.value.selected] : null;
      input = el('select', { id: `feature-${spec.name}`, onchange: apply },
        el('option', { value: '' }, '\u2014'),
        spec.options.map((o, i) => el('option', { value: i, selected: o === chosen }, o)));
    } else {
      input = el('input', { id: `feature-${spec.name}`, value: f && f.value.type === 'strings' ? f.value.values.join(',') : '', placeholder: 'FROM-TO', onchange: apply });
    }
    hard.addEventListener('change', apply);
    rows.push(el('label', { title: spec.description, for: `feature-${spec.name}` }, spec.name), input,
      spec.constraint ? el('label', {}, hard, 'must') : el('span', { class: 'hint' }, 'preference'));
  }
  const body = el('div', {},
    el('div', { class: 'form-grid' }, el('label', {}, 'type'), typeSel, el('span'),
      el('label', {}, 'location'), el('span', {}, x, y), el('span')),
    el('h2', {}, 'Features and constraints'),
    el('p', { class: 'hint' }, 'A feature set here guides which case is retrieved; "must" makes it a hard constraint of the auction.'),
    el('div', { class: 'form-grid' }, rows));
  openDialog(`Task ${task.id}`, body, [
    el('button', {
      id: 'task-delete', onclick: () => {
        S.request.tasks = S.request.tasks.filter((t) => t !== task);
        closeDialog();
        drawPremissionMap();
      },
    }, 'Delete task'),
    el('button', { class: 'primary', id: 'task-done', onclick: () => { closeDialog(); drawPremissionMap(); } }, 'Done'),
  ]);
}

function drawTeamOn(view, layer, opts = {}) {
  const g = view.layer(layer);
  for (const r of S.team.robot) {
    g.append(view.robotMark(r, r.position, robotColour(r.id), { class: opts.faded ? 'faded' : '', title: `${r.id}: ${r.vehicle}` }));
  }
}

function drawPremissionMap() {
  const v = views.pre;
  if (!v) return;
  const want = S.maps[S.preMap];
  if (!v.map || v.map.name !== want.map.name) v.setMap(want.map, want.mines);
  for (const name of ['zones', 'lines', 'tasks', 'robots', 'notes']) v.clear(name);
  drawZones(v, S.request);
  drawTeamOn(v, 'robots');
  const u = v.unit;
  const plan = S.plan;
  const failed = new Map((plan ? plan.failures : []).map((f) => [f.task_id, f]));
  const assigned = new Map((plan ? plan.assignments : []).map((a) => [a.task_id, a]));
  const tasks = S.request.tasks;
  if (plan) {
    const planTasks = (plan.request && plan.request.tasks) || [];
    for (const a of plan.assignments) {
      const t = planTasks.find((x) => x.id === a.task_id);
      const r = plan.team.robot.find((x) => x.id === a.robot);
      if (!t || !t.location || !r) continue;
      const [x1, y1] = v.at(r.position);
      const [x2, y2] = v.at(t.location);
      const colour = robotColour(r.id);
      const why = `${a.robot} \u2192 task ${a.task_id} ${a.task}: bid ${fmt(a.bid, 3)}. ${a.why}\n${(a.terms || []).map((term) => `${term.name} ${fmt(term.score, 2)}: ${term.detail}`).join('\n')}\ncase ${a.case_id}`;
      v.layer('lines').append(svgEl('g', { class: 'assignment-group', dataset: { task: a.task_id, robot: a.robot } },
        svgEl('line', { x1, y1, x2, y2, class: 'assignment', stroke: colour }, svgEl('title', {}, why)),
        svgEl('text', { x: (x1 + x2) / 2, y: (y1 + y2) / 2 - u * 0.5, class: 'assignment-label', fill: colour, 'font-size': u * 1.6, 'text-anchor': 'middle' },
          `${a.robot} ${fmt(a.bid, 2)}`, svgEl('title', {}, why))));
    }
  }
  for (const t of tasks) {
    if (!t.location) continue;
    const [x, y] = v.at(t.location);
    const f = failed.get(t.id);
    const a = assigned.get(t.id);
    const cls = `task clickable${f ? ' failed' : ''}${a ? ' assigned' : ''}`;
    const feats = (t.features || []).map((ft) => `${ft.name}=${describeValue(ft.value)}`).join(', ');
    const cons = (t.constraints || []).map((ft) => `${ft.name}=${describeValue(ft.value)}`).join(', ');
    const g = svgEl('g', { class: cls, dataset: { task: t.id }, onclick: () => taskDialog(t) },
      svgEl('rect', { x: x - u, y: y - u, width: 2 * u, height: 2 * u, transform: `rotate(45 ${x} ${y})` }),
      svgEl('text', { x: x + u * 1.6, y: y + u * 0.5, 'font-size': u * 1.6 }, `${t.id} ${taskLabel(t.name)}`),
      svgEl('title', {}, `task ${t.id} ${t.name}${feats ? `\nfeatures: ${feats}` : ''}${cons ? `\nmust: ${cons}` : ''}`));
    v.layer('tasks').append(g);
    if (f) {
      const w = u * 32;
      const h = u * 45;
      const left = x + u * 2 + w > v.width ? x - u * 2 - w : x + u * 2;
      const top = Math.min(Math.max(0, y - u * 2), v.height - u * 24);
      const div = el('div', { class: 'advice', style: `font-size:${u * 1.45}px`, dataset: { task: f.task_id } },
        el('b', {}, `No robot for task ${f.task_id} ${f.task}`),
        el('p', {}, f.reason),
        f.closest && f.closest.length ? el('p', {}, `Closest: ${f.closest.map((c) => `${c.robot} lacks ${c.lacks.join(', ')}`).join('; ')}`) : null,
        (f.fixes || []).map((fix) => el('p', { class: 'fix' }, `Fix: ${fix}`)));
      const fo = svgEl('foreignObject', { x: left, y: top, width: w, height: h, class: 'advice-box clickable' });
      fo.append(div);
      v.layer('notes').append(fo);
    }
  }
}

async function plan() {
  if (!S.request.tasks.length) throw new Error('place at least one task on the map first (pick a task on the left, click the map)');
  status('planning\u2026');
  const body = { request: S.request, team: S.team, allocator: $('pre-allocator').value, hybrid: $('pre-hybrid').checked };
  const p = await Api.post('/api/plan', body);
  S.plan = p;
  setDoc({ kind: 'plan', value: p });
  drawPremissionMap();
  renderPlanResults($('pre-results'), p);
  status(p.status === 'ok'
    ? `planned: ${p.assignments.length} task${p.assignments.length === 1 ? '' : 's'} allocated`
    : `no plan: ${p.failures.length} task${p.failures.length === 1 ? '' : 's'} without a robot (the advice is on the map)`,
  p.status !== 'ok');
}

function provenanceText(plan, robot) {
  const p = plan.provenance && plan.provenance[robot];
  if (!p) return '';
  const bits = [p.role];
  if (p.task_id !== undefined) {
    const a = plan.assignments.find((x) => x.task_id === p.task_id);
    if (a) bits.push(`task ${a.task_id} ${a.task}`);
  }
  if (p.case_id) bits.push(`case ${p.case_id}${p.similarity !== undefined ? ` (similarity ${fmt(p.similarity, 3)})` : ''}`);
  return bits.join(', ');
}

function fsaCard(title, fsa, prov, onOpen) {
  return el('div', { class: 'card' },
    el('h3', {}, title, onOpen ? el('button', { class: 'small', style: 'margin-left:8px', onclick: onOpen }, 'inspect') : null),
    prov ? el('div', { class: 'prov' }, prov) : null,
    drawFsa(fsa, { maxWidth: 620 }));
}

function renderPlanResults(box, p) {
  const tasks = p.assignments.length + p.failures.length;
  const verdict = p.status === 'ok'
    ? `Every task has a robot: ${tasks} task${tasks === 1 ? '' : 's'}, ${p.team.robot.length} robots, allocator ${p.allocator || '-'}${p.design === 'hybrid' ? ', hybrid design' : ''}.`
    : `Not every task has a robot: ${p.failures.length} of ${tasks} left without one.`;
  const parts = [el('div', { class: `verdict ${p.status}` }, verdict)];
  if (p.assignments.length) {
    parts.push(el('table', { class: 'assignments' },
      el('tr', {}, ['task', 'robot', 'bid', 'why', 'case'].map((h) => el('th', {}, h))),
      p.assignments.map((a) => el('tr', { dataset: { task: a.task_id } },
        el('td', {}, `${a.task_id} ${a.task}`), el('td', {}, a.robot), el('td', {}, fmt(a.bid, 3)),
        el('td', { title: (a.terms || []).map((t) => `${t.name}: ${t.detail}`).join('\n') }, a.why), el('td', {}, a.case_id)))));
  }
  for (const f of p.failures) {
    parts.push(el('div', { class: 'failure' },
      el('b', {}, `Task ${f.task_id} ${f.task}: `), f.reason,
      f.unmet && f.unmet.length ? el('div', {}, `No robot meets: ${f.unmet.join(', ')}`) : null,
      (f.closest || []).map((c) => el('div', {}, `Closest: ${c.robot} lacks ${c.lacks.join(', ')}`)),
      (f.fixes || []).map((x) => el('div', { class: 'fix' }, `Fix: ${x}`))));
  }
  if (p.warnings && p.warnings.length) parts.push(el('ul', { class: 'warnings' }, p.warnings.map((w) => el('li', {}, w))));
  const cards = el('div', { class: 'cards' });
  for (const [robot, fsa] of Object.entries(p.robots)) {
    cards.append(fsaCard(`robot ${robot}`, fsa, provenanceText(p, robot), () => { S.sel = `robot:${robot}`; showTab('inspect'); }));
  }
  if (Object.keys(p.robots).length) parts.push(el('h2', {}, 'Each robot\u2019s FSA'), cards);
  fill(box, ...parts);
}

// ---------------------------------------------------------------- runtime wizard

function worldOf(mt) { return S.worlds.find((w) => w.mission_type === mt); }

function setupRuntime() {
  const box = $('mission-types');
  for (const w of S.worlds) {
    box.append(el('label', { title: w.world },
      el('input', {
        type: 'radio', name: 'mission-type', value: w.mission_type, checked: w.mission_type === S.runtime.missionType,
        onchange: () => { S.runtime.missionType = w.mission_type; S.runtime.deploy = []; drawRuntimeMap(); },
      }),
      el('span', {}, el('b', {}, w.mission_type), ` ${w.description}`)));
  }
  views.rt = new MapView($('rt-map-svg'));
  views.rt.onclick = (pt) => {
    if (S.pick) { S.pick(pt); return; }
    deployDialog(null, pt);
  };
  $('assemble-button').addEventListener('click', guarded(assemble));
  $('deploy-clear').addEventListener('click', () => { S.runtime.deploy = []; drawRuntimeMap(); });
}

function deployDialog(point, at) {
  const p = point || { at, robots: [] };
  const boxes = S.team.robot.map((r) => {
    const elsewhere = S.runtime.deploy.find((d) => d !== p && d.robots.includes(r.id));
    return el('label', {}, el('input', { type: 'checkbox', value: r.id, checked: p.robots.includes(r.id), class: 'deploy-robot', dataset: { robot: r.id } }),
      `${r.id} (${r.vehicle})${elsewhere ? ` \u2014 now at ${fmt(elsewhere.at[0], 0)}, ${fmt(elsewhere.at[1], 0)}` : ''}`);
  });
  const body = el('div', {}, el('p', {}, `Deployment point at ${fmt(p.at[0], 0)}, ${fmt(p.at[1], 0)}: the robots that deploy here.`),
    el('div', { class: 'stack' }, boxes));
  const err = openDialog('Deploy robots', body, [
    point ? el('button', { onclick: () => { S.runtime.deploy = S.runtime.deploy.filter((d) => d !== p); closeDialog(); drawRuntimeMap(); } }, 'Remove point') : null,
    el('button', { onclick: closeDialog }, 'Cancel'),
    el('button', {
      class: 'primary', id: 'deploy-ok', onclick: () => {
        const chosen = [...document.querySelectorAll('.deploy-robot:checked')].map((i) => i.value);
        if (!chosen.length) { err.textContent = 'choose at least one robot for this point'; return; }
        for (const d of S.runtime.deploy) if (d !== p) d.robots = d.robots.filter((r) => !chosen.includes(r));
        p.robots = chosen;
        if (!point) S.runtime.deploy.push(p);
        S.runtime.deploy = S.runtime.deploy.filter((d) => d.robots.length);
        closeDialog();
        drawRuntimeMap();
      },
    }, 'OK'),
  ]);
}

function drawRuntimeMap() {
  const v = views.rt;
  if (!v || !S.runtime.missionType) return;
  const w = worldOf(S.runtime.missionType);
  const m = S.maps[w.map];
  $('runtime-map-name').textContent = `${w.mission_type} is rehearsed on the ${w.map} map: ${w.world}`;
  if (!v.map || v.map.name !== m.map.name) v.setMap(m.map, m.mines);
  for (const name of ['robots', 'deploy', 'lines']) v.clear(name);
  const deployed = new Set(S.runtime.deploy.flatMap((d) => d.robots));
  for (const r of S.team.robot) {
    v.layer('robots').append(v.robotMark(r, r.position, robotColour(r.id), { class: deployed.has(r.id) || r.leader ? '' : 'faded', title: `${r.id}: ${r.vehicle}${r.leader ? ', leader' : ''}` }));
  }
  const u = v.unit;
  S.runtime.deploy.forEach((d, i) => {
    const [x, y] = v.at(d.at);
    for (const id of d.robots) {
      const r = S.team.robot.find((o) => o.id === id);
      if (!r) continue;
      const [rx, ry] = v.at(r.position);
      v.layer('lines').append(svgEl('line', { x1: rx, y1: ry, x2: x, y2: y, class: 'deploy-line' }));
    }
    v.layer('deploy').append(svgEl('g', { class: 'deploy-point clickable', dataset: { point: i }, onclick: () => deployDialog(d) },
      svgEl('path', { d: `M${x},${y} L${x},${y - u * 3} L${x + u * 2},${y - u * 2.3} L${x},${y - u * 1.6}` }),
      svgEl('text', { x: x + u * 0.6, y: y + u * 1.6, 'font-size': u * 1.5 }, d.robots.join(', ')),
      svgEl('title', {}, `deployment point ${i + 1}: ${d.robots.join(', ')}`)));
  });
}

async function assemble() {
  const mt = S.runtime.missionType;
  if (!mt) throw new Error('choose a mission type on the left first');
  const deploy = {};
  for (const d of S.runtime.deploy) for (const r of d.robots) deploy[r] = d.at;
  const robots = S.team.robot.filter((r) => deploy[r.id] || r.leader);
  if (!Object.keys(deploy).length) throw new Error('click the map to place a deployment point and choose the robots that deploy there');
  status('assembling\u2026');
  const p = await Api.post('/api/assemble', { mission_type: mt, team: { robot: robots }, deploy, globals: runtimeGlobals() });
  setDoc({ kind: 'plan', value: p });
  renderRuntimeResults($('rt-results'), p);
  status(`assembled: leader and ${Object.values(p.provenance).filter((x) => x.role === 'bidder').length} bidders`);
}

function renderRuntimeResults(box, p) {
  const leader = Object.entries(p.provenance).find(([, x]) => x.role === 'leader');
  const bidders = Object.entries(p.provenance).filter(([, x]) => x.role === 'bidder');
  const parts = [el('div', { class: 'verdict ok' },
    `Runtime design, mission type ${p.mission_type}: leader ${leader ? leader[0] : '-'}, ${bidders.length} bidder${bidders.length === 1 ? '' : 's'}; the leader auctions tasks as the mission finds them.`)];
  if (p.warnings && p.warnings.length) parts.push(el('ul', { class: 'warnings' }, p.warnings.map((w) => el('li', {}, w))));
  const cards = el('div', { class: 'cards' });
  if (leader) {
    cards.append(fsaCard(`leader ${leader[0]}`, p.robots[leader[0]], provenanceText(p, leader[0]), () => { S.sel = `robot:${leader[0]}`; showTab('inspect'); }));
  }
  if (bidders.length) {
    const [id] = bidders[0];
    cards.append(fsaCard(`bidder ${id}`, p.robots[id], `${provenanceText(p, id)}; the same FSA for ${bidders.map(([b]) => b).join(', ')} but for the deployment point`,
      () => { S.sel = `robot:${id}`; showTab('inspect'); }));
  }
  parts.push(el('h2', {}, 'The leader and bidder FSAs'), cards);
  const subs = Object.keys(p.sub_fsas || {});
  if (subs.length) {
    parts.push(el('h2', {}, 'Tasks a bidder may win'), el('div', { class: 'chips' }, subs.map((s) => el('span', {}, s))));
  }
  fill(box, ...parts);
}

// ---------------------------------------------------------------- inspect and modify

function setDoc(doc) {
  S.doc = doc;
  S.sel = null;
  S.diagnostics = [];
  S.faults = [];
  S.rehearsal = null;
  S.complaints = [];
  S.repair = null;
  // A view of the document open now shows the new one (a plan can arrive while it is open).
  const open = document.querySelector('.tab.active');
  if (open && open.id === 'tab-inspect') renderInspect();
  if (open && open.id === 'tab-rehearse') renderRehearseSetup();
}

function fsaKeys() {
  if (!S.doc) return [];
  const v = S.doc.value;
  if (S.doc.kind === 'plan') {
    return [...Object.keys(v.robots || {}).map((r) => `robot:${r}`), ...Object.keys(v.sub_fsas || {}).map((s) => `sub:${s}`)];
  }
  return [...(v.robot || []).map((r) => `robot:${r.id}`), ...Object.keys(v.sub_fsa || {}).map((s) => `sub:${s}`)];
}

function getFsa(key) {
  if (!S.doc || !key) return null;
  const v = S.doc.value;
  const [kind, ...rest] = key.split(':');
  const name = rest.join(':');
  if (S.doc.kind === 'plan') return kind === 'robot' ? v.robots[name] : (v.sub_fsas || {})[name];
  if (kind === 'robot') { const r = (v.robot || []).find((x) => x.id === name); return r && r.fsa; }
  return (v.sub_fsa || {})[name];
}

function keyLabel(key) {
  const [kind, ...rest] = key.split(':');
  const name = rest.join(':');
  if (kind === 'sub') return `sub-FSA ${name}`;
  const prov = S.doc.kind === 'plan' && S.doc.value.provenance ? S.doc.value.provenance[name] : null;
  return `${name}${prov ? ` (${prov.role})` : ''}`;
}

function setupInspect() {
  $('save-plan').addEventListener('click', () => {
    if (!S.doc) { status('no plan to save yet', true); return; }
    const name = (S.doc.value.name || 'plan').replace(/[^A-Za-z0-9_-]+/g, '-');
    download(`${name}${S.doc.kind === 'plan' ? '' : '.mission'}.json`, `${JSON.stringify(S.doc.value, null, 2)}\n`, 'application/json');
    status(`saved ${name}.json: armada simulate, validate and export read it`);
  });
  $('export-button').addEventListener('click', guarded(async () => {
    if (!S.doc) throw new Error('no plan to download yet');
    const out = await Api.post('/api/export', { document: S.doc.value, format: $('export-format').value });
    download(out.filename, out.text, out.media_type);
    status(`downloaded ${out.filename}`);
  }));
  $('save-case').addEventListener('click', () => saveCaseDialog());
}

function renderInspect() {
  const info = $('doc-info');
  const list = $('fsa-list');
  list.replaceChildren();
  if (!S.doc) {
    info.textContent = 'No plan yet: plan or assemble one, or open a file.';
    $('fsa-view').replaceChildren();
    $('fsa-editor').replaceChildren();
    $('diagnostics').replaceChildren();
    return;
  }
  const v = S.doc.value;
  $('save-plan').textContent = S.doc.kind === 'plan' ? 'Save plan (JSON)' : 'Save mission (JSON)';
  info.textContent = S.doc.kind === 'plan'
    ? `plan "${v.name}": ${v.design} design, ${v.status}`
    : `mission "${v.name}"`;
  const keys = fsaKeys();
  if (!S.sel || !keys.includes(S.sel)) S.sel = keys[0] || null;
  for (const k of keys) {
    list.append(el('button', { class: k === S.sel ? 'selected' : '', dataset: { fsa: k }, onclick: () => { S.sel = k; renderInspect(); } }, keyLabel(k)));
  }
  renderFsaView();
  renderEditor();
  validateSoon(0);
}

function errorsFor(key) {
  const states = new Set();
  const transitions = new Set();
  for (const d of S.diagnostics) {
    if (d.severity !== 'error' || diagOwner(d) !== key) continue;
    for (const part of d.place) {
      if (part.part === 'state') states.add(part.id);
      if (part.part === 'transition') transitions.add(part.number - 1);
    }
  }
  return { states, transitions };
}

function diagOwner(d) {
  const first = d.place[0];
  if (!first) return null;
  if (first.part === 'robot') return `robot:${first.id}`;
  if (first.part === 'sub_fsa') return `sub:${first.name}`;
  return null;
}

function renderFsaView() {
  const fsa = getFsa(S.sel);
  const box = $('fsa-view');
  if (!fsa) { box.replaceChildren(); return; }
  box.replaceChildren(el('h3', {}, keyLabel(S.sel)), drawFsa(fsa, {
    errors: errorsFor(S.sel),
    onState: (id) => focusElement(`state:${id}`),
    onTransition: (i) => focusElement(`transition:${i + 1}`),
  }));
}

function focusElement(elKey) {
  for (const f of document.querySelectorAll('#fsa-editor fieldset')) f.classList.toggle('selected', f.dataset.el === elKey);
  const f = document.querySelector(`#fsa-editor fieldset[data-el="${CSS.escape(elKey)}"]`);
  if (f) f.scrollIntoView({ block: 'nearest' });
}

let redrawTimer = null;
function changed(structural) {
  if (structural) renderEditor();
  clearTimeout(redrawTimer);
  redrawTimer = setTimeout(renderFsaView, 150);
  validateSoon(250);
}

let validateTimer = null;
let validateSeq = 0;
function validateSoon(delay) {
  clearTimeout(validateTimer);
  validateTimer = setTimeout(guarded(async () => {
    if (!S.doc) return;
    const seq = ++validateSeq;
    let out;
    try {
      out = await Api.post('/api/validate', { document: S.doc.value });
    } catch (e) {
      if (seq !== validateSeq) return;
      S.diagnostics = [];
      $('diagnostics').replaceChildren(el('div', { class: 'diag error' }, e.message));
      return;
    }
    if (seq !== validateSeq) return;
    S.diagnostics = out.diagnostics;
    renderDiagnostics();
    markInvalid();
    renderFsaView();
  }), delay);
}

function placeText(place) {
  return place.map((p) => {
    switch (p.part) {
      case 'robot': return `robot ${p.id}`;
      case 'sub_fsa': return `sub-FSA ${p.name}`;
      case 'state': return `state ${p.id} (${p.behavior})`;
      case 'transition': return `transition ${p.number} (${p.from} -${p.trigger}-> ${p.to})`;
      case 'param': return `parameter ${p.name}`;
      default: return `${p.part} ${p.name || p.id || ''}`;
    }
  }).join(', ');
}

function renderDiagnostics() {
  const box = $('diagnostics');
  const errors = S.diagnostics.filter((d) => d.severity === 'error').length;
  const head = errors
    ? el('div', { class: 'diag error', id: 'diag-summary' }, `${errors} error${errors === 1 ? '' : 's'}, ${S.diagnostics.length - errors} warning${S.diagnostics.length - errors === 1 ? '' : 's'}`)
    : el('div', { class: 'ok', id: 'diag-summary' }, S.diagnostics.length ? `valid, with ${S.diagnostics.length} warning${S.diagnostics.length === 1 ? '' : 's'}` : 'valid: no problems');
  box.replaceChildren(head, ...S.diagnostics.map((d) => el('div', {
    class: `diag ${d.severity}`,
    onclick: () => {
      const owner = diagOwner(d);
      if (owner && owner !== S.sel) { S.sel = owner; renderInspect(); }
      const st = d.place.find((p) => p.part === 'state');
      const tr = d.place.find((p) => p.part === 'transition');
      if (st) focusElement(`state:${st.id}`);
      if (tr) focusElement(`transition:${tr.number}`);
    },
  }, `${d.severity}: ${placeText(d.place)}${d.place.length ? ': ' : ''}${d.message}`)));
}

function markInvalid() {
  for (const e of document.querySelectorAll('#fsa-editor .invalid')) { e.classList.remove('invalid'); e.removeAttribute('title'); }
  for (const e of document.querySelectorAll('#fsa-editor .err')) e.remove();
  for (const d of S.diagnostics) {
    if (d.severity !== 'error' || diagOwner(d) !== S.sel) continue;
    const st = d.place.find((p) => p.part === 'state');
    const tr = d.place.find((p) => p.part === 'transition');
    const pa = d.place.find((p) => p.part === 'param');
    const key = st ? `state:${st.id}` : tr ? `transition:${tr.number}` : null;
    const fs = key ? document.querySelector(`#fsa-editor fieldset[data-el="${CSS.escape(key)}"]`) : document.querySelector('#fsa-editor fieldset.fsa-head');
    if (!fs) continue;
    const target = pa ? fs.querySelector(`[data-param="${CSS.escape(pa.name)}"]`) : null;
    if (target) { target.classList.add('invalid'); target.title = d.message; }
    fs.append(el('div', { class: 'err' }, pa ? `${pa.name}: ${d.message}` : d.message));
  }
}

function paramType(spec) { return spec ? spec.type : null; }

function formatValue(v, type) {
  if (v === undefined || v === null) return '';
  if (type === 'point' && Array.isArray(v) && v.length === 2) return `${v[0]}, ${v[1]}`;
  if (type === 'points' && Array.isArray(v) && v.every((p) => Array.isArray(p))) return v.map((p) => p.join(', ')).join('; ');
  if (typeof v === 'string') return v;
  return JSON.stringify(v);
}

function parseValue(text, type) {
  const t = text.trim();
  if (t === '') return undefined;
  const num = (s) => { const n = Number(s); return s.trim() !== '' && isFinite(n) ? n : null; };
  switch (type) {
    case 'number': case 'integer': { const n = num(t); return n === null ? t : n; }
    case 'bool': return t === 'true' ? true : t === 'false' ? false : t;
    case 'point': {
      const ps = t.replace(/^\[|\]$/g, '').split(/[\s,]+/).filter(Boolean).map(num);
      return ps.length === 2 && ps.every((x) => x !== null) ? ps : t;
    }
    case 'points': {
      const pts = t.split(';').map((p) => p.replace(/[[\]]/g, '').split(/[\s,]+/).filter(Boolean).map(num));
      return pts.every((p) => p.length === 2 && p.every((x) => x !== null)) ? pts : t;
    }
    case null: try { return JSON.parse(t); } catch (_) { return t; }
    default: return t;
  }
}

function paramRow(target, spec, name) {
  const type = paramType(spec);
  const value = target.params ? target.params[name] : undefined;
  const set = (v) => {
    target.params = target.params || {};
    if (v === undefined) delete target.params[name]; else target.params[name] = v;
    if (!Object.keys(target.params).length) delete target.params;
    changed(false);
  };
  let input;
  if (type === 'choice' || type === 'bool') {
    const options = type === 'bool' ? ['true', 'false'] : spec.options;
    const cur = value === undefined ? '' : String(value);
    input = el('select', { dataset: { param: name, type: type || 'any' }, onchange: (e) => set(e.target.value === '' ? undefined : parseValue(e.target.value, type)) },
      el('option', { value: '' }, `default${spec.default !== undefined && spec.default !== null ? ` (${formatValue(spec.default, type)})` : ''}`),
      [...options, ...(cur && !options.includes(cur) ? [cur] : [])].map((o) => el('option', { value: o, selected: o === cur }, o)));
  } else {
    const placeholder = spec ? (spec.default !== undefined && spec.default !== null ? `default ${formatValue(spec.default, type)}` : 'required') : '';
    input = el('input', {
      type: 'text', value: formatValue(value, type), placeholder, dataset: { param: name, type: type || 'any' },
      oninput: (e) => set(parseValue(e.target.value, type)),
    });
  }
  const unitText = spec && spec.unit && !['gain', 'fraction', 'map'].includes(spec.unit) ? ` (${spec.unit})` : '';
  return el('div', { class: 'row', title: spec ? `${spec.description}${spec.min !== undefined ? `; ${spec.min} to ${spec.max}` : ''}` : 'not a parameter of this primitive' },
    el('span', { class: 'name' }, name + unitText), input,
    spec ? null : el('button', { class: 'small', title: 'remove', onclick: () => set(undefined) || changed(true) }, '\u2715'));
}

function renameState(fsa, from, to) {
  for (const s of fsa.state) if (s.id === from) s.id = to;
  for (const t of fsa.transition || []) { if (t.from === from) t.from = to; if (t.to === from) t.to = to; }
  if (fsa.start === from) fsa.start = to;
}

function subFsaNames() {
  if (!S.doc) return [];
  return Object.keys(S.doc.kind === 'plan' ? S.doc.value.sub_fsas || {} : S.doc.value.sub_fsa || {});
}

function renderEditor() {
  const box = $('fsa-editor');
  const fsa = getFsa(S.sel);
  if (!fsa) { box.replaceChildren(el('p', { class: 'hint' }, 'Choose an FSA on the left.')); return; }
  fsa.state = fsa.state || [];
  const ids = fsa.state.map((s) => s.id);
  const stateOptions = (cur) => [...ids, ...(ids.includes(cur) ? [] : [cur])].map((id) => el('option', { value: id, selected: id === cur }, id));
  const parts = [];
  parts.push(el('fieldset', { class: 'fsa-head' }, el('legend', {}, 'FSA'),
    el('div', { class: 'row' }, el('span', { class: 'name' }, 'start state'),
      el('select', { id: 'fsa-start', onchange: (e) => { fsa.start = e.target.value; changed(true); } }, stateOptions(fsa.start)))));
  fsa.state.forEach((s) => {
    const prim = S.cat.behaviors.find((b) => b.name === s.behavior);
    const idInput = el('input', {
      type: 'text', value: s.id, class: 'state-id', 'aria-label': 'state id',
      onchange: (e) => { const to = e.target.value.trim(); if (to && to !== s.id) { renameState(fsa, s.id, to); changed(true); } },
    });
    const behaviors = S.cat.behaviors.map((b) => b.name);
    const beh = el('select', { class: 'behavior', onchange: (e) => { s.behavior = e.target.value; changed(true); } },
      [...behaviors, ...(behaviors.includes(s.behavior) ? [] : [s.behavior])].map((b) => el('option', { value: b, selected: b === s.behavior }, b)));
    const rows = [el('div', { class: 'row' }, idInput, beh,
      el('button', {
        class: 'small', title: 'remove the state and its transitions',
        onclick: () => { fsa.state = fsa.state.filter((x) => x !== s); fsa.transition = (fsa.transition || []).filter((t) => t.from !== s.id && t.to !== s.id); changed(true); },
      }, '\u2715'))];
    if ((prim && prim.assemblage) || s.run) {
      rows.push(el('div', { class: 'row' }, el('span', { class: 'name' }, 'runs'),
        el('select', { onchange: (e) => { if (e.target.value) s.run = e.target.value; else delete s.run; changed(true); } },
          el('option', { value: '' }, '\u2014'), subFsaNames().map((n) => el('option', { value: n, selected: n === s.run }, n)))));
    }
    const names = new Set([...(prim ? prim.params.map((p) => p.name) : []), ...Object.keys(s.params || {})]);
    for (const n of names) rows.push(paramRow(s, prim && prim.params.find((p) => p.name === n), n));
    parts.push(el('fieldset', { dataset: { el: `state:${s.id}` } }, el('legend', {}, `state ${s.id}${s.id === fsa.start ? ' (start)' : ''}`), rows));
  });
  parts.push(el('button', {
    id: 'add-state', onclick: () => {
      let n = fsa.state.length + 1;
      while (fsa.state.some((s) => s.id === `State${n}`)) n += 1;
      fsa.state.push({ id: `State${n}`, behavior: 'Stop' });
      changed(true);
    },
  }, 'Add a state'));
  (fsa.transition || []).forEach((t, i) => {
    const prim = S.cat.triggers.find((b) => b.name === t.trigger);
    const triggers = S.cat.triggers.map((b) => b.name);
    const rows = [el('div', { class: 'row' },
      el('select', { class: 'from', 'aria-label': 'from', onchange: (e) => { t.from = e.target.value; changed(true); } }, stateOptions(t.from)),
      '\u2192',
      el('select', { class: 'to', 'aria-label': 'to', onchange: (e) => { t.to = e.target.value; changed(true); } }, stateOptions(t.to)),
      el('button', { class: 'small', title: 'remove', onclick: () => { fsa.transition.splice(i, 1); changed(true); } }, '\u2715')),
    el('div', { class: 'row' }, el('span', { class: 'name' }, 'when'),
      el('select', { class: 'trigger', 'aria-label': 'trigger', onchange: (e) => { t.trigger = e.target.value; changed(true); } },
        [...triggers, ...(triggers.includes(t.trigger) ? [] : [t.trigger])].map((b) => el('option', { value: b, selected: b === t.trigger }, b))))];
    const names = new Set([...(prim ? prim.params.map((p) => p.name) : []), ...Object.keys(t.params || {})]);
    for (const n of names) rows.push(paramRow(t, prim && prim.params.find((p) => p.name === n), n));
    parts.push(el('fieldset', { dataset: { el: `transition:${i + 1}` } }, el('legend', {}, `transition ${i + 1}`), rows));
  });
  parts.push(el('button', {
    id: 'add-transition', onclick: () => {
      fsa.transition = fsa.transition || [];
      fsa.transition.push({ from: fsa.start, to: fsa.start, trigger: 'Immediate' });
      changed(true);
    },
  }, 'Add a transition'));
  fill(box, ...parts);
  markInvalid();
}

function saveCaseDialog() {
  if (!S.doc || S.doc.kind !== 'plan') { status('only a plan\u2019s robot FSA can be saved as a case: plan or assemble one first', true); return; }
  if (!S.sel || !S.sel.startsWith('robot:')) { status('choose a robot\u2019s FSA on the left first', true); return; }
  const robot = S.sel.slice('robot:'.length);
  const prov = S.doc.value.provenance[robot] || {};
  const base = `${(prov.case_id || robot).replace(/[^A-Za-z0-9._-]/g, '-')}-edited`;
  const id = el('input', { id: 'case-id', value: base });
  const name = el('input', { id: 'case-name', value: `${prov.case_id || robot}, as edited in armada serve` });
  const notes = el('textarea', { id: 'case-notes', rows: 3, placeholder: 'what is different about it' });
  const err = openDialog(`Save the FSA of ${robot} as a case`, el('div', { class: 'form-grid' },
    el('label', {}, 'id'), id, el('span'), el('label', {}, 'name'), name, el('span'), el('label', {}, 'notes'), notes, el('span')), [
    el('button', { onclick: closeDialog }, 'Cancel'),
    el('button', {
      class: 'primary', id: 'case-save', onclick: async () => {
        try {
          const out = await Api.post('/api/cases', { plan: S.doc.value, robot, id: id.value.trim(), name: name.value.trim(), notes: notes.value });
          closeDialog();
          status(`saved case ${out.case.id} in the library`);
          renderCaseList();
        } catch (e) { err.textContent = e.message; }
      },
    }, 'Save'),
  ]);
}

// ---------------------------------------------------------------- rehearse

const FAULT_KINDS = ['drive', 'radio', 'fuel_leak'];

function setupRehearse() {
  views.sim = new MapView($('sim-map-svg'));
  $('fault-add').addEventListener('click', () => {
    if (!S.doc || S.doc.kind !== 'plan') { status('no plan to rehearse yet', true); return; }
    const first = S.doc.value.team.robot[0];
    S.faults.push({ robot: first ? first.id : '', kind: 'drive', at: 30 });
    renderFaults();
  });
  $('simulate-button').addEventListener('click', guarded(() => simulate()));
  views.sim.onclick = (pt) => {
    if (S.zoneDraw) { addZoneCorner(pt); return; }
    if (S.rehearsal) pointComplaint(pt);
  };
  $('sim-map-svg').addEventListener('click', (e) => {
    if (!S.rehearsal || !e.target.closest) return;
    if (S.zoneDraw) {
      // While drawing, a click on the first corner closes the zone; one on a robot or a
      // waypoint is a corner like any other.
      if (e.target.closest('.zone-first')) closeZone();
      else if (e.target.closest('.clickable')) addZoneCorner(views.sim.fromEvent(e));
      return;
    }
    const g = e.target.closest('#sim-map-svg .robot');
    if (g) { robotComplaint(g.dataset.robot); return; }
    const w = e.target.closest('#sim-map-svg .waypoint');
    if (w) pointComplaint([Number(w.dataset.x), Number(w.dataset.y)], w.dataset.robot);
  });
  $('sim-map-svg').addEventListener('mousemove', (e) => {
    if (!S.zoneDraw || !S.zoneDraw.corners.length) return;
    S.zoneDraw.pointer = views.sim.fromEvent(e);
    drawZoneDraft();
  });
  $('zone-draw').addEventListener('click', startZone);
  $('zone-close').addEventListener('click', closeZone);
  $('zone-cancel').addEventListener('click', cancelZone);
  document.addEventListener('keydown', (e) => {
    if (!S.zoneDraw) return;
    const typing = ['INPUT', 'SELECT', 'TEXTAREA'].includes(document.activeElement && document.activeElement.tagName);
    if (e.key === 'Escape') cancelZone();
    else if (e.key === 'Enter' && !typing) { e.preventDefault(); closeZone(); } else if (e.key === 'Backspace' && !typing && S.zoneDraw.corners.length) {
      e.preventDefault();
      S.zoneDraw.corners.pop();
      zoneTools();
      drawZoneDraft();
    }
  });
  $('play-button').addEventListener('click', () => (S.play.playing ? pause() : play()));
  $('timeline').addEventListener('input', (e) => {
    pause();
    const reh = S.rehearsal;
    if (!reh) return;
    S.play.t = reh.frames[Number(e.target.value)].t;
    drawAt(S.play.t);
  });
}

function renderRehearseSetup() {
  const info = $('sim-info');
  if (!S.doc || S.doc.kind !== 'plan') {
    info.textContent = S.doc ? 'A mission without a plan: rehearse a plan (plan or assemble one, or open a plan file).' : 'No plan yet: plan or assemble one, or open a plan file.';
  } else {
    const v = S.doc.value;
    info.textContent = `plan "${v.name}" (${v.design}${v.mission_type ? ` ${v.mission_type}` : ''})`;
  }
  renderFaults();
}

function renderFaults() {
  const box = $('faults');
  box.replaceChildren();
  const team = S.doc && S.doc.kind === 'plan' ? S.doc.value.team.robot : [];
  S.faults.forEach((f, i) => {
    const robot = team.find((r) => r.id === f.robot);
    const kinds = [...FAULT_KINDS, ...((robot && robot.sensors) || []).map((s) => `sensor:${s}`)];
    box.append(el('div', { class: 'fault' },
      el('select', { 'aria-label': 'robot', onchange: (e) => { f.robot = e.target.value; renderFaults(); } }, team.map((r) => el('option', { value: r.id, selected: r.id === f.robot }, r.id))),
      el('select', { 'aria-label': 'fault', onchange: (e) => { f.kind = e.target.value; } }, kinds.map((k) => el('option', { value: k, selected: k === f.kind }, k))),
      '@', el('input', { type: 'number', min: 0, step: 1, value: f.at, 'aria-label': 'seconds', onchange: (e) => { f.at = Number(e.target.value); } }), 's',
      el('button', { class: 'small', onclick: () => { S.faults.splice(i, 1); renderFaults(); } }, '\u2715')));
  });
}

function rehearsalBody() {
  const body = { plan: S.doc.value, seed: Number($('sim-seed').value || 1), faults: S.faults };
  if ($('sim-limit').value) body.time_limit = Number($('sim-limit').value);
  return body;
}

async function simulate(opts = {}) {
  if (!S.doc || S.doc.kind !== 'plan') throw new Error('no plan to rehearse: plan or assemble one, or open a plan file');
  if (!opts.keepCompare) { S.beforeRepair = null; $('repair-compare').replaceChildren(); }
  $('problems').replaceChildren();
  pause();
  if (S.zoneDraw) cancelZone();
  status('rehearsing on the server\u2026');
  $('playback-state').textContent = 'running';
  const body = rehearsalBody();
  body.lesion = $('sim-lesion').checked;
  let reh;
  try { reh = await Api.post('/api/simulate', body); } catch (e) { $('playback-state').textContent = 'failed'; throw e; }
  S.rehearsal = reh;
  views.sim.setMap(reh.map, reh.mines);
  drawWaypoints();
  const tl = $('timeline');
  tl.max = reh.frames.length - 1;
  tl.value = 0;
  S.play = { t: 0, playing: false, last: 0, index: -1 };
  renderMetrics(reh.metrics);
  drawAt(0);
  $('playback-state').textContent = 'ready';
  const m = reh.metrics;
  status(`rehearsed: ${m.success ? 'success' : 'failure'} after ${fmt(m.time, 1)} s, ${m.tasks_done} of ${m.tasks_total} tasks done; press play`, !m.success);
  if (S.doc.value.design === 'runtime') {
    S.repair = null;
    renderComplaints();
    $('problems').replaceChildren(el('div', { class: 'hint' }, 'Repair takes a pre-mission or hybrid plan: a runtime plan finds its tasks as it runs.'));
  } else {
    await findRepairs();
  }
}

// ---------------------------------------------------------------- repair

function robotNow(robot, t) {
  const reh = S.rehearsal;
  const k = reh.robots.findIndex((r) => r.id === robot);
  if (k < 0) return null;
  const f = reh.frames[frameIndex(reh.frames, t)];
  return { pos: [f.robots[k][0], f.robots[k][1]], state: reh.states[f.robots[k][4]] || '' };
}

// The points of a plan's FSAs (a state's Goal_Location, a list of waypoints ...), by robot:
// what a point complaint is about.
function planPoints(plan) {
  const isPoint = (v) => Array.isArray(v) && v.length === 2 && v.every((c) => typeof c === 'number');
  const out = [];
  for (const [robot, fsa] of Object.entries(plan.robots || {})) {
    const fsas = [fsa];
    for (const st of fsa.state || []) if (st.run && plan.sub_fsas && plan.sub_fsas[st.run]) fsas.push(plan.sub_fsas[st.run]);
    for (const f of fsas) {
      for (const st of f.state || []) {
        for (const v of Object.values(st.params || {})) {
          if (isPoint(v)) out.push({ robot, at: v, state: st.id });
          else if (Array.isArray(v)) for (const w of v) if (isPoint(w)) out.push({ robot, at: w, state: st.id });
        }
      }
    }
  }
  return out;
}

// The request's zones (NoFlyZone, NoCommZone ...: its polygon features), drawn under the rest.
function drawZones(v, request) {
  const u = v.unit;
  const features = [...((request && request.globals) || []), ...((request && request.tasks) || []).flatMap((t) => t.features || [])];
  for (const f of features) {
    if (!f.value || f.value.type !== 'polygons') continue;
    for (const poly of f.value.polygons || []) {
      if (!Array.isArray(poly) || poly.length < 3) continue;
      const pts = poly.map((c) => v.at(c).join(',')).join(' ');
      const [x, y] = v.at(poly[0]);
      v.layer('zones').append(svgEl('g', { class: 'zone', dataset: { zone: f.name } },
        svgEl('polygon', { points: pts }),
        svgEl('text', { x, y: y - u * 0.6, 'font-size': u * 1.4 }, f.name),
        svgEl('title', {}, `${f.name}: robots keep out`)));
    }
  }
}

function drawWaypoints() {
  const v = views.sim;
  v.clear('zones');
  if (!S.doc || S.doc.kind !== 'plan') return;
  drawZones(v, S.doc.value.request);
  if (S.doc.value.design === 'runtime') return;
  const u = v.unit;
  for (const p of planPoints(S.doc.value)) {
    const [x, y] = v.at(p.at);
    const c = robotColour(p.robot);
    v.layer('zones').append(svgEl('g', { class: 'waypoint clickable', dataset: { robot: p.robot, x: p.at[0], y: p.at[1] } },
      svgEl('line', { x1: x - u * 0.8, y1: y - u * 0.8, x2: x + u * 0.8, y2: y + u * 0.8, stroke: c }),
      svgEl('line', { x1: x - u * 0.8, y1: y + u * 0.8, x2: x + u * 0.8, y2: y - u * 0.8, stroke: c }),
      svgEl('circle', { cx: x, cy: y, r: u * 1.2, class: 'hit' }),
      svgEl('title', {}, `${p.robot}'s waypoint (${p.state}) at ${fmt(p.at[0])}, ${fmt(p.at[1])}: click to complain about it`)));
  }
}

function problemPlace(p) {
  if (p.at) return p.at;
  if (p.point) return p.point.at;
  if (p.complaint && p.complaint.near) return p.complaint.near;
  if (p.robot && S.rehearsal) {
    const now = robotNow(p.robot, p.time != null ? p.time : S.rehearsal.frames[S.rehearsal.frames.length - 1].t);
    if (now) return now.pos;
  }
  return null;
}

function problemWhere(p) {
  const parts = [];
  if (p.robot) parts.push(`robot ${p.robot}`);
  if (p.state) parts.push(`state ${p.state}`);
  if (p.time != null) parts.push(`${fmt(p.time, 1)} s`);
  return parts.join(' \u00b7 ');
}

function summaryText(s) {
  return `${s.success ? 'success' : 'failure'}: ${s.tasks_done} of ${s.tasks_total} tasks done in ${fmt(s.time, 1)} s, ${s.problems} problem${s.problems === 1 ? '' : 's'}`;
}

// The body of /api/repair: the rehearsal's, the complaints in the command line's words, and
// the no-fly and no-comm zones drawn on the map added to (a copy of) the plan's request, where
// armada-repair reads those kinds of zone from.
function repairBody() {
  const body = rehearsalBody();
  body.complaints = S.complaints.filter((c) => c.text).map((c) => c.text);
  const drawn = S.complaints.filter((c) => c.zone && c.zone.feature);
  if (drawn.length && body.plan.request) {
    body.plan = JSON.parse(JSON.stringify(body.plan));
    const globals = body.plan.request.globals = body.plan.request.globals || [];
    for (const c of drawn) {
      let g = globals.find((f) => f.name === c.zone.feature && f.value && f.value.type === 'polygons');
      if (!g) {
        const spec = S.vocab.global.find((x) => x.name === c.zone.feature);
        g = { id: spec ? spec.id : 0, name: c.zone.feature, value: { type: 'polygons', polygons: [], selected: 0 } };
        globals.push(g);
      }
      g.value.polygons.push(c.zone.corners);
    }
  }
  return body;
}

async function findRepairs() {
  if (!S.doc || S.doc.kind !== 'plan' || !S.rehearsal) return;
  $('problems').replaceChildren(el('div', { class: 'hint' }, 'looking for problems and repairs\u2026'));
  S.repair = null;
  renderComplaints();
  drawProblemMarks();
  const body = repairBody();
  let out;
  try { out = await Api.post('/api/repair', body); } catch (e) { $('problems').replaceChildren(el('div', { class: 'error' }, e.message)); throw e; }
  S.repair = out;
  renderComplaints();
  renderRepairs();
}

function renderComplaints() {
  fill($('complaints'), ...S.complaints.map((c, i) => el('div', { class: 'complaint', dataset: c.zone ? { zone: `${c.zone.kind}-${drawnZoneNumber(c)}` } : {} },
    el('span', {}, `complaint: ${complaintLabel(c)}`, c.zone ? el('span', { class: 'entries' }, ` \u2014 ${zoneEntriesText(c)}`) : null),
    el('button', { class: 'small', title: 'withdraw it', onclick: guarded(async () => { S.complaints.splice(i, 1); await findRepairs(); }) }, '\u2715'))));
}

function complaintLabel(c) {
  if (!c.zone) return c.label;
  return `robots keep out of ${zoneKind(c.zone.kind).words} ${drawnZoneNumber(c)} (${c.zone.corners.length} corners)`;
}

function renderRepairs() {
  const out = S.repair;
  const box = $('problems');
  if (!out) { box.replaceChildren(); return; }
  if (!out.problems.length) {
    fill(box, el('div', { class: 'verdict ok', id: 'repair-verdict' }, `No problems (seed ${out.seed}): nothing to repair.`));
  } else {
    const said = out.problems.filter((p) => p.kind === 'complaint').length;
    const found = out.problems.length - said;
    const parts = [];
    if (found) parts.push(`${found} problem${found === 1 ? '' : 's'} found`);
    if (said) parts.push(`${said} complaint${said === 1 ? '' : 's'}`);
    const b = out.before;
    fill(box, el('div', { class: 'verdict failed', id: 'repair-verdict' },
      `${parts.join(' and ')} (seed ${out.seed}: ${b.success ? 'success' : 'failure'}, ${b.tasks_done} of ${b.tasks_total} tasks done in ${fmt(b.time, 1)} s)`),
      out.problems.map((p, k) => {
        const repairs = out.repairs.filter((r) => r.problem === k);
        return el('div', { class: 'problem', dataset: { problem: k } },
          el('div', {}, el('b', {}, `${k + 1}. `), p.message),
          el('div', { class: 'where' }, problemWhere(p)),
          repairs.length ? repairs.map((r) => el('div', { class: 'repair', dataset: { repair: r.number } },
            el('button', { class: 'small apply-repair', dataset: { repair: r.number }, onclick: guarded(() => applyRepair(r.number)) }, `Apply ${r.number}`), ' ',
            el('span', { class: r.fixed ? 'fixes' : 'nofix' }, r.fixed ? 'fixes it' : 'does not fix it'), `: ${r.description}`,
            el('div', { class: 'why' }, `why: ${r.reason}; rehearsed: ${summaryText(r.after)}`)))
            : el('div', { class: 'hint' }, 'no repair found'));
      }));
  }
  drawProblemMarks();
}

function drawProblemMarks() {
  const v = views.sim;
  v.clear('notes');
  if (!S.rehearsal) return;
  const u = v.unit;
  for (const c of S.complaints) {
    if (!c.zone) continue;
    const n = drawnZoneNumber(c);
    const words = `${zoneKind(c.zone.kind).words} ${n}`;
    const [x, y] = v.at(c.zone.corners[0]);
    v.layer('notes').append(svgEl('g', { class: 'drawn-zone', dataset: { zone: `${c.zone.kind}-${n}` } },
      svgEl('polygon', { points: c.zone.corners.map((p) => v.at(p).join(',')).join(' ') }),
      svgEl('text', { x, y: y - u * 0.6, 'font-size': u * 1.4 }, words),
      svgEl('title', {}, `${words}: ${zoneKind(c.zone.kind).forbids}`)));
  }
  if (!S.repair) return;
  const placed = [];
  S.repair.problems.forEach((p, k) => {
    const at = problemPlace(p);
    if (!at) return;
    const [x, y] = v.at(at);
    // Problems at one place share a circle; their numbers stand side by side.
    const here = placed.filter(([px, py]) => Math.hypot(px - x, py - y) < u).length;
    placed.push([x, y]);
    v.layer('notes').append(svgEl('g', { class: 'problem-mark', dataset: { problem: k } },
      svgEl('circle', { cx: x, cy: y, r: u * 2.2 }),
      svgEl('text', { x: x - u * 3.2 + here * u * 1.6, y: y - u * 2.2, 'font-size': u * 1.6 }, `${k + 1}`),
      svgEl('title', {}, `${k + 1}. ${p.message}`)));
  });
  for (const c of S.complaints) {
    if (!c.at) continue;
    const [x, y] = v.at(c.at);
    v.layer('notes').append(svgEl('circle', { class: 'complaint-mark', cx: x, cy: y, r: u * 1.6 }));
  }
}

function complain(text, label, at, zone) {
  closeDialog();
  S.complaints.push({ text, label, at, zone });
  return findRepairs();
}

// ---------------------------------------------------------------- a zone drawn on the rehearsal

// The kinds of zone armada-repair knows: a forbidden zone is the operator's complaint
// (`zone:X,Y;...`); no-fly and no-comm zones are the request's NoFlyZone and NoCommZone.
const ZONE_KINDS = [
  { kind: 'forbidden', words: 'forbidden zone', forbids: 'no robot may enter', label: 'forbidden: no robot may enter' },
  { kind: 'no_fly', feature: 'NoFlyZone', words: 'no-fly zone', forbids: 'no aircraft may enter', label: 'no-fly: no aircraft may enter (a NoFlyZone of the request)' },
  { kind: 'no_comm', feature: 'NoCommZone', words: 'no-comm zone', forbids: 'no robot should enter: its radio would be cut off', label: 'no-comm: radio is cut off inside (a NoCommZone of the request)' },
];

function zoneKind(kind) { return ZONE_KINDS.find((k) => k.kind === kind) || ZONE_KINDS[0]; }

// The number armada-repair gives a drawn zone: forbidden zones in the order drawn; a no-fly or
// no-comm zone after the request's own zones of its kind.
function drawnZoneNumber(c) {
  const same = S.complaints.filter((o) => o.zone && o.zone.kind === c.zone.kind);
  let own = 0;
  const request = S.doc && S.doc.value && S.doc.value.request;
  if (c.zone.feature && request) {
    const g = (request.globals || []).find((f) => f.name === c.zone.feature && f.value && f.value.type === 'polygons');
    own = g ? (g.value.polygons || []).filter((p) => Array.isArray(p) && p.length >= 3).length : 0;
  }
  return own + same.indexOf(c) + 1;
}

// The robots the repair found entering a drawn zone: who, when, in which state.
function zoneEntries(c) {
  if (!S.repair) return null;
  const n = drawnZoneNumber(c);
  return S.repair.problems.filter((p) => p.kind === 'zone_entered' && p.zone === c.zone.kind && p.number === n);
}

function zoneEntriesText(c) {
  const entries = zoneEntries(c);
  if (!entries) return 'looking for the robots that enter it\u2026';
  if (!entries.length) return 'no robot enters it';
  return `entered by ${entries.map((p) => `${p.robot} at ${fmt(p.time, 1)} s in ${p.state}`).join(', ')}`;
}

function startZone() {
  const plan = S.doc && S.doc.value;
  if (!S.rehearsal || !plan) { status('rehearse the plan first: a zone is drawn on its rehearsal', true); return; }
  if (plan.design === 'runtime') { status('repair takes a pre-mission or hybrid plan', true); return; }
  pause();
  S.zoneDraw = { corners: [], pointer: null };
  zoneTools();
  drawZoneDraft();
  status('click the zone\u2019s corners on the map; click its first corner, Close zone or Enter to close it; Backspace drops the last corner, Escape cancels');
}

function zoneTools() {
  const drawing = !!S.zoneDraw;
  $('zone-draw').hidden = drawing;
  $('zone-close').hidden = !drawing;
  $('zone-cancel').hidden = !drawing;
  $('zone-close').disabled = !drawing || S.zoneDraw.corners.length < 3;
  $('sim-map-svg').classList.toggle('drawing', drawing);
}

function addZoneCorner(pt) {
  S.zoneDraw.corners.push(pt);
  zoneTools();
  drawZoneDraft();
}

// The zone being drawn: its corners (the first one larger: click it to close), the polygon so
// far, and a line from the last corner to the pointer.
function drawZoneDraft(closed) {
  const v = views.sim;
  v.clear('draw');
  const z = S.zoneDraw;
  if (!z) return;
  const u = v.unit;
  const pts = z.corners.map((c) => v.at(c));
  const g = svgEl('g', { class: 'zone-draft' });
  if (pts.length >= 3 || (closed && pts.length)) g.append(svgEl('polygon', { points: pts.map((p) => p.join(',')).join(' ') }));
  else if (pts.length === 2) g.append(svgEl('polyline', { points: pts.map((p) => p.join(',')).join(' ') }));
  if (!closed && pts.length && z.pointer) {
    const [lx, ly] = pts[pts.length - 1];
    const [px, py] = v.at(z.pointer);
    g.append(svgEl('line', { class: 'rubber', x1: lx, y1: ly, x2: px, y2: py }));
  }
  pts.forEach((p, i) => g.append(svgEl('circle', {
    cx: p[0], cy: p[1], r: u * (i === 0 ? 0.9 : 0.6), class: i === 0 ? 'zone-first clickable' : 'zone-corner',
  })));
  v.layer('draw').append(g);
}

function closeZone() {
  const z = S.zoneDraw;
  if (!z) return;
  if (z.corners.length < 3) { status('a zone needs three corners or more: click the map to add one', true); return; }
  const corners = z.corners.slice();
  drawZoneDraft(true);
  S.zoneDraw = null;
  zoneTools();
  const request = S.doc.value.request;
  const kind = el('select', { id: 'zone-kind' }, ZONE_KINDS.map((k) => el('option', {
    value: k.kind, disabled: !!k.feature && !request, title: k.feature && !request ? 'the plan carries no request to add it to' : k.forbids,
  }, k.label)));
  openDialog(`A zone of ${corners.length} corners the robots must keep out of`,
    el('div', {},
      el('div', { class: 'form-grid' }, el('label', { for: 'zone-kind' }, 'what it forbids'), kind, el('span')),
      el('div', { class: 'hint' }, `corners: ${corners.map((c) => `(${fmt(c[0], 0)}, ${fmt(c[1], 0)})`).join(' ')}`),
      el('div', { class: 'hint' }, 'Repair lists the robots that enter it (when, in which state) and ways round it, each rehearsed again.')),
    [el('button', { id: 'zone-submit', class: 'primary', onclick: guarded(() => submitZone(corners, kind.value)) }, 'Complain'),
      el('button', { id: 'zone-dialog-cancel', onclick: cancelZone }, 'Cancel')]);
}

async function submitZone(corners, kind) {
  const k = zoneKind(kind);
  const zone = { kind: k.kind, feature: k.feature || null, corners };
  const text = k.feature ? null : `zone:${corners.map((c) => `${c[0]},${c[1]}`).join(';')}`;
  status(`looking for the robots that enter the ${k.words}\u2026`);
  await complain(text, null, null, zone);
  const c = S.complaints.find((o) => o.zone === zone);
  if (c) status(`${k.words} ${drawnZoneNumber(c)}: ${zoneEntriesText(c)}`);
}

function cancelZone() {
  const open = !!$('dialog').querySelector('#zone-kind');
  if (!S.zoneDraw && !open) return;
  S.zoneDraw = null;
  zoneTools();
  if (open) closeDialog();
  views.sim.clear('draw');
  status('no zone drawn');
}

function robotComplaint(robot) {
  const plan = S.doc && S.doc.value;
  if (!plan || plan.design === 'runtime') { status('repair takes a pre-mission or hybrid plan', true); return; }
  if (!plan.robots[robot]) { status(`${robot} has no FSA in the plan to complain about`, true); return; }
  const now = robotNow(robot, S.play.t);
  const state = now && now.state ? now.state.split(' > ').pop() : null;
  const task = (plan.assignments || []).find((a) => a.robot === robot);
  const choices = [
    el('button', { id: 'complain-robot', onclick: guarded(() => complain(`robot:${robot}`, `${robot} does the wrong thing`, now && now.pos)) }, 'It does the wrong thing'),
  ];
  if (state) {
    choices.push(el('button', { id: 'complain-behavior', onclick: guarded(() => complain(`behavior:${robot}:${state}`, `${robot}'s state ${state} should be switched`, now && now.pos)) }, `Its state ${state} is wrong`));
  }
  if (task) {
    choices.push(el('button', { id: 'complain-task', onclick: guarded(() => complain(`task:${task.task_id}`, `task ${task.task_id} ${task.task} went wrong`, now && now.pos)) }, `Its task ${task.task_id} went wrong`));
  }
  openDialog(`Complain about ${robot} at t = ${fmt(S.play.t, 1)} s`,
    el('div', { class: 'hint' }, `Now ${state ? `in ${now.state}` : 'idle'}. Repair finds what in the plan is responsible and proposes changes, each rehearsed again.`),
    [...choices, el('button', { onclick: closeDialog }, 'Cancel')]);
}

function pointComplaint(pt, whose) {
  const plan = S.doc && S.doc.value;
  if (!plan || plan.design === 'runtime') return;
  const robots = Object.keys(plan.robots || {});
  if (!robots.length) return;
  const near = robots.map((r) => ({ r, d: (() => { const n = robotNow(r, S.play.t); return n ? Math.hypot(n.pos[0] - pt[0], n.pos[1] - pt[1]) : 1e12; })() }))
    .sort((a, b) => a.d - b.d)[0].r;
  const chosen = whose && robots.includes(whose) ? whose : near;
  const who = el('select', { id: 'complain-point-robot' }, robots.map((r) => el('option', { value: r, selected: r === chosen }, r)));
  const to = el('input', { id: 'complain-point-to', placeholder: 'x, y (optional)' });
  const err = openDialog(`A waypoint near (${fmt(pt[0], 0)}, ${fmt(pt[1], 0)}) is wrong`,
    el('div', { class: 'form-grid' }, el('label', {}, 'whose'), who, el('span'), el('label', {}, 'it belongs at'), to, el('span')),
    [el('button', { id: 'complain-point', class: 'primary', onclick: guarded(async () => {
      const txt = to.value.trim();
      let dest = '';
      if (txt) {
        const m = txt.split(',').map((x) => Number(x.trim()));
        if (m.length !== 2 || m.some((x) => !Number.isFinite(x))) { err.textContent = `expected x, y, found "${txt}"`; return; }
        dest = `=${m[0]},${m[1]}`;
      }
      await complain(`point:${who.value}:${pt[0]},${pt[1]}${dest}`, `${who.value}'s waypoint near (${fmt(pt[0], 0)}, ${fmt(pt[1], 0)}) ${dest ? `belongs at (${dest.slice(1)})` : 'is wrong'}`, pt);
    }) }, 'Complain'), el('button', { onclick: closeDialog }, 'Cancel')]);
}

async function applyRepair(number) {
  status(`applying repair ${number}\u2026`);
  const body = repairBody();
  body.apply = number;
  const out = await Api.post('/api/repair', body);
  const a = out.applied;
  // The drawn no-fly and no-comm zones went in a copy of the request; no repair changes the
  // request, so the repaired plan keeps the plan's own.
  a.plan.request = S.doc.value.request;
  const before = { doc: S.doc, metrics: S.rehearsal.metrics, faults: S.faults.slice() };
  // A drawn zone is about the world, not the plan: it stays, so the re-run shows whether the
  // repaired plan keeps out of it (the other complaints were about the plan as it was).
  const zones = S.complaints.filter((c) => c.zone);
  setDoc({ kind: 'plan', value: a.plan });
  S.faults = before.faults;
  S.complaints = zones;
  renderFaults();
  S.beforeRepair = before;
  await simulate({ keepCompare: true });
  const m = S.rehearsal.metrics;
  const row = (k, b, x) => el('tr', {}, el('th', {}, k), el('td', {}, b), el('td', {}, x));
  fill($('repair-compare'), el('div', { class: 'compare', id: 'repair-applied' },
    el('div', { class: `verdict ${a.after.success ? 'ok' : 'failed'}` }, `Applied repair ${number}: ${a.description}`),
    el('div', { class: 'hint' }, `why: ${a.reason}; rehearsed again on seed ${out.seed}`),
    el('table', {}, el('tr', {}, el('th', {}, ''), el('th', {}, 'before'), el('th', {}, 'after')),
      row('outcome', a.before.success ? 'success' : 'failure', m.success ? 'success' : 'failure'),
      row('tasks done', `${a.before.tasks_done} of ${a.before.tasks_total}`, `${m.tasks_done} of ${m.tasks_total}`),
      row('time', `${fmt(a.before.time, 1)} s`, `${fmt(m.time, 1)} s`),
      row('problems', a.before.problems, S.repair ? S.repair.problems.length : a.after.problems)),
    el('button', { class: 'small', id: 'repair-undo', onclick: guarded(undoRepair) }, 'Undo')));
  status(`applied repair ${number}: before ${summaryText(a.before)}; after ${summaryText(a.after)}`, !a.after.success);
}

async function undoRepair() {
  const b = S.beforeRepair;
  if (!b) return;
  const zones = S.complaints.filter((c) => c.zone);
  setDoc(b.doc);
  S.faults = b.faults;
  S.complaints = zones;
  renderFaults();
  await simulate();
  status('the repair is undone: the plan as it was');
}

function play() {
  const reh = S.rehearsal;
  if (!reh) return;
  const end = reh.frames[reh.frames.length - 1].t;
  if (S.play.t >= end) S.play.t = 0;
  S.play.playing = true;
  S.play.last = performance.now();
  $('play-button').innerHTML = '&#10074;&#10074;';
  $('playback-state').textContent = 'playing';
  requestAnimationFrame(tick);
}

function pause() {
  if (!S.play.playing) return;
  S.play.playing = false;
  $('play-button').innerHTML = '&#9654;';
  $('playback-state').textContent = 'paused';
}

function tick(now) {
  if (!S.play.playing || !S.rehearsal) return;
  const reh = S.rehearsal;
  const end = reh.frames[reh.frames.length - 1].t;
  S.play.t += ((now - S.play.last) / 1000) * Number($('sim-speed').value);
  S.play.last = now;
  if (S.play.t >= end) {
    S.play.t = end;
    drawAt(end);
    S.play.playing = false;
    $('play-button').innerHTML = '&#9654;';
    $('playback-state').textContent = 'ended';
    return;
  }
  drawAt(S.play.t);
  requestAnimationFrame(tick);
}

function frameIndex(frames, t) {
  let lo = 0;
  let hi = frames.length - 1;
  while (lo < hi) {
    const mid = (lo + hi + 1) >> 1;
    if (frames[mid].t <= t) lo = mid; else hi = mid - 1;
  }
  return lo;
}

function drawAt(t) {
  const reh = S.rehearsal;
  const v = views.sim;
  const i = frameIndex(reh.frames, t);
  const f = reh.frames[i];
  const g = reh.frames[Math.min(i + 1, reh.frames.length - 1)];
  const w = g.t > f.t ? Math.min(1, Math.max(0, (t - f.t) / (g.t - f.t))) : 0;
  const lerp = (a, b) => a + (b - a) * w;
  $('timeline').value = i;
  $('sim-clock').textContent = `t = ${fmt(t, 1)} s / ${fmt(reh.frames[reh.frames.length - 1].t, 1)} s`;
  v.clear('play');
  const layer = v.layer('play');
  const u = v.unit;
  reh.robots.forEach((r, k) => {
    const colour = robotColour(r.id);
    const pts = reh.frames.slice(0, i + 1).map((fr) => v.at([fr.robots[k][0], fr.robots[k][1]]).join(','));
    layer.append(svgEl('polyline', { points: pts.join(' '), class: 'trail', stroke: colour }));
  });
  reh.vessels.forEach((vs, k) => {
    const [x, y] = v.at([lerp(f.vessels[k][0], g.vessels[k][0]), lerp(f.vessels[k][1], g.vessels[k][1])]);
    layer.append(svgEl('g', {}, svgEl('circle', { cx: x, cy: y, r: u * 1.1, class: 'vessel' }),
      svgEl('text', { x: x + u * 1.4, y: y - u, 'font-size': u * 1.3 }, `${vs.id} (${vs.class})`)));
  });
  reh.objects.forEach((o, k) => {
    const [x, y] = v.at([f.objects[k][0], f.objects[k][1]]);
    layer.append(svgEl('rect', { x: x - u * 0.7, y: y - u * 0.7, width: u * 1.4, height: u * 1.4, class: `object${f.objects[k][2] ? ' disposed' : ''}` },
      svgEl('title', {}, `${o.id} (${o.class})`)));
  });
  for (const [k, c] of f.mines.entries()) {
    const m = v.layer('mines').children[k];
    if (m) m.classList.toggle('cleared', c);
  }
  const now = [];
  reh.robots.forEach((r, k) => {
    const a = f.robots[k];
    const b = g.robots[k];
    const state = reh.states[a[4]] || '';
    const lost = a[5] === 2;
    layer.append(v.robotMark(r, [lerp(a[0], b[0]), lerp(a[1], b[1])], robotColour(r.id), {
      class: lost ? 'lost clickable' : 'clickable', label: state ? `${r.id}: ${state.split(' > ').pop()}` : r.id, title: `${r.id} (${r.vehicle}): ${state}; fuel ${fmt(a[3] * 100, 0)}%`,
    }));
    now.push(el('tr', {}, el('td', {}, r.id), el('td', {}, state), el('td', {}, `${fmt(a[3] * 100, 0)}%`),
      el('td', {}, ['active', 'finished', 'lost'][a[5]])));
  });
  if (S.play.index !== i) {
    S.play.index = i;
    $('robots-now').replaceChildren(el('table', {}, el('tr', {}, ['robot', 'state', 'fuel', ''].map((h) => el('th', {}, h))), now));
    renderEvents(f.t);
  }
}

function eventText(e) {
  if (e.type === 'world') return e.what;
  const who = e.robot;
  switch (e.event) {
    case 'entered': return `${who} entered ${e.fsa ? `${e.fsa} > ` : ''}${e.state} (${e.behavior})${e.trigger ? ` on ${e.trigger}` : ''}`;
    case 'finished': return `${who} finished in ${e.state}`;
    case 'cnp': {
      const rest = Object.entries(e).filter(([k]) => !['type', 't', 'robot', 'event', 'cnp'].includes(k)).map(([k, x]) => `${k} ${typeof x === 'number' ? fmt(x, 3) : JSON.stringify(x)}`);
      return `${who} CNP ${e.cnp}: ${rest.join(', ')}`;
    }
    default: {
      const rest = Object.entries(e).filter(([k]) => !['type', 't', 'robot', 'event'].includes(k)).map(([k, x]) => `${k} ${JSON.stringify(x)}`);
      return `${who} ${e.event}${rest.length ? `: ${rest.join(', ')}` : ''}`;
    }
  }
}

function renderEvents(t) {
  const reh = S.rehearsal;
  const shown = [];
  for (const e of reh.events) {
    if (e.t > t + 1e-9) break;
    shown.push(e);
  }
  const last = shown.slice(-80).reverse();
  fill($('events'), ...last.map((e) => el('div', { class: `ev ${e.type}` }, `${fmt(e.t, 1)} s  ${eventText(e)}`)),
    reh.events_truncated ? el('div', { class: 'hint' }, '(the trace was long: later events are left out)') : null);
}

function renderMetrics(m) {
  const row = (k, v) => el('tr', {}, el('th', {}, k), el('td', {}, v));
  const parts = [el('div', { class: m.success ? 'metrics-ok' : 'metrics-bad', id: 'metrics-verdict' },
    m.success ? `success after ${fmt(m.time, 1)} s` : `failure after ${fmt(m.time, 1)} s`),
  el('table', {},
    row('tasks done', `${m.tasks_done} of ${m.tasks_total}`), row('tasks failed', m.tasks_failed),
    row('reallocations', m.reallocations), row('robots lost', m.robots_lost),
    row('messages', `${m.messages_sent} sent, ${m.messages_lost} lost`))];
  parts.push(el('table', {}, el('tr', {}, el('th', {}, 'task'), el('th', {}, 'outcome')),
    m.tasks.map((t) => el('tr', {}, el('td', {}, t.id),
      el('td', {}, t.status === 'done' ? `done at ${fmt(t.at, 1)} s by ${t.robot}` : t.status === 'failed' ? `failed: ${t.reason}` : 'open')))));
  if (m.auctions && m.auctions.length) {
    parts.push(el('table', {}, el('tr', {}, el('th', {}, 'auction'), el('th', {}, 'outcome')),
      m.auctions.map((a) => el('tr', {}, el('td', {}, `${a.task} ${a.name}`), el('td', {}, `${a.done ? 'done' : 'not done'}: ${a.detail}; held by ${a.contractors.join(' then ') || 'nobody'}`)))));
  }
  fill($('metrics'), ...parts);
}

// ---------------------------------------------------------------- case library

function setupCases() {
  let timer = null;
  $('case-search').addEventListener('input', () => { clearTimeout(timer); timer = setTimeout(renderCaseList, 200); });
  $('case-kind').addEventListener('change', renderCaseList);
}

const renderCaseList = guarded(async () => {
  const q = encodeURIComponent($('case-search').value);
  const kind = encodeURIComponent($('case-kind').value);
  const out = await Api.get(`/api/cases?q=${q}&kind=${kind}`);
  $('case-list').replaceChildren(el('div', { class: 'hint' }, `${out.cases.length} case${out.cases.length === 1 ? '' : 's'}`),
    el('table', {}, el('tr', {}, ['id', 'kind', 'for', 'rating'].map((h) => el('th', {}, h))),
      out.cases.map((c) => el('tr', {
        class: c.id === S.caseSel ? 'selected' : '', dataset: { case: c.id }, title: c.name,
        onclick: () => showCase(c.id),
      }, el('td', {}, c.id), el('td', {}, c.kind), el('td', {}, c.key || ''), el('td', {}, `${fmt(c.score, 2)} (${c.rating.good}+ ${c.rating.bad}-)`)))));
});

const showCase = guarded(async (id) => {
  S.caseSel = id;
  for (const tr of document.querySelectorAll('#case-list tr[data-case]')) tr.classList.toggle('selected', tr.dataset.case === id);
  const out = await Api.get(`/api/cases/${encodeURIComponent(id)}`);
  const c = out.case;
  const rate = (verdict) => guarded(async () => {
    const r = await Api.post(`/api/cases/${encodeURIComponent(id)}/rate`, { verdict });
    status(`rated ${id} ${verdict}: now ${fmt(r.score, 2)} (${r.good} good, ${r.bad} bad)`);
    await showCase(id);
    await renderCaseList();
  });
  const cards = el('div', { class: 'cards' });
  for (const r of c.mission.robot || []) cards.append(fsaCard(`robot ${r.id}`, r.fsa));
  for (const [name, f] of Object.entries(c.mission.sub_fsa || {})) cards.append(fsaCard(`sub-FSA ${name}`, f));
  fill($('case-view'),
    el('h2', {}, `${c.case_kind} case`), el('h3', { id: 'case-title' }, `${c.id}: ${c.name}`),
    el('div', {}, `rating ${fmt(out.score, 2)} (${c.good || 0} good, ${c.bad || 0} bad) `,
      el('button', { class: 'small', id: 'rate-good', onclick: rate('good') }, 'good'), ' ',
      el('button', { class: 'small', id: 'rate-bad', onclick: rate('bad') }, 'bad')),
    el('h2', {}, 'Index'), el('div', { class: 'chips' }, Object.entries(c.index || {}).map(([k, v]) => el('span', {}, `${k} = ${v}`))),
    c.slot && c.slot.length ? [el('h2', {}, 'Slots (what adaptation fills in)'),
      el('ul', {}, c.slot.map((s) => el('li', {}, `${s.fill}: ${s.state ? `state ${s.state}` : `transition ${s.transition}`} ${s.param}${s.sub_fsa ? ` in ${s.sub_fsa}` : ''}`)))] : null,
    c.notes ? el('p', { class: 'hint' }, c.notes) : null,
    el('h2', {}, 'FSAs'), cards,
    el('details', {}, el('summary', {}, 'TOML'), el('pre', {}, out.toml)));
});

// ---------------------------------------------------------------- opening files

function setupUpload() {
  $('file-input').addEventListener('change', guarded(async (e) => {
    const file = e.target.files[0];
    e.target.value = '';
    if (!file) return;
    const text = await file.text();
    const out = await Api.post('/api/import', { document: text, name: file.name });
    const errors = out.diagnostics.filter((d) => d.severity === 'error').length;
    const note = `${file.name}: ${out.summary.split('\n')[0]}${errors ? ` (${errors} error${errors === 1 ? '' : 's'})` : ''}`;
    if (out.kind === 'request') {
      S.request = out.document;
      S.request.tasks = S.request.tasks || [];
      S.request.globals = S.request.globals || [];
      try {
        const m = await Api.get(`/api/maps/${encodeURIComponent(S.request.overlay || '')}`);
        S.preMap = m.name;
        $('pre-map').value = m.name;
      } catch (_) { /* an overlay armada has no map of: keep the map shown */ }
      S.plan = null;
      $('pre-results').replaceChildren();
      renderGlobals($('pre-globals'));
      renderGlobals($('rt-globals'));
      showTab('premission');
      drawPremissionMap();
    } else if (out.kind === 'team') {
      await setTeam(out.document);
    } else {
      setDoc({ kind: out.kind, value: out.document });
      showTab('inspect');
    }
    status(note, errors > 0);
  }));
}

// ---------------------------------------------------------------- tabs and start

function showTab(name) {
  for (const b of document.querySelectorAll('#tabs button')) b.classList.toggle('active', b.dataset.tab === name);
  for (const s of document.querySelectorAll('.tab')) s.classList.toggle('active', s.id === `tab-${name}`);
  if (name === 'premission') drawPremissionMap();
  if (name === 'runtime') drawRuntimeMap();
  if (name === 'inspect') renderInspect();
  if (name === 'rehearse') renderRehearseSetup();
  if (name === 'cases') renderCaseList();
}

async function boot() {
  window.__armadaErrors = [];
  window.addEventListener('error', (e) => window.__armadaErrors.push(String(e.message)));
  window.addEventListener('unhandledrejection', (e) => window.__armadaErrors.push(String(e.reason)));
  const [vocab, cat, maps, worlds, team, info] = await Promise.all([
    Api.get('/api/vocabulary'), Api.get('/api/primitives'), Api.get('/api/maps'), Api.get('/api/worlds'),
    Api.get('/api/team/example'), Api.get('/api/info'),
  ]);
  S.vocab = vocab;
  S.cat = cat;
  S.team = team;
  S.worlds = worlds.worlds;
  for (const m of maps.maps) S.maps[m.name] = await Api.get(`/api/maps/${encodeURIComponent(m.name)}`);
  S.preMap = S.maps.shore ? 'shore' : Object.keys(S.maps)[0];
  S.request = newRequest(S.preMap);
  S.runtime.missionType = S.worlds.length ? S.worlds[0].mission_type : null;
  for (const b of document.querySelectorAll('#tabs button')) b.addEventListener('click', () => showTab(b.dataset.tab));
  $('dialog-backdrop').addEventListener('click', (e) => { if (e.target === $('dialog-backdrop')) closeDialog(); });
  document.addEventListener('keydown', (e) => { if (e.key === 'Escape') closeDialog(); });
  setupPremission();
  setupRuntime();
  setupInspect();
  setupRehearse();
  setupCases();
  setupUpload();
  $('pre-map').value = S.preMap;
  renderGlobals($('pre-globals'));
  renderGlobals($('rt-globals'));
  renderTeam();
  drawPremissionMap();
  drawRuntimeMap();
  status(`armada ${info.version}: ${info.cases} cases in ${info.store}; the example team of ${team.robot.length} robots`);
  document.body.dataset.ready = 'true';
}

boot().catch((e) => { status(`the wizard could not start: ${e.message}`, true); });
