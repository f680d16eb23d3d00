// armada's page: an FSA drawn as MissionLab draws one: behaviours (states) as circles,
// perceptual triggers (transitions) as arrows. States are laid out in columns by their
// distance from the start state; the start state has a double ring.
'use strict';

let fsaMarkerId = 0;

function fsaLayout(fsa) {
  const states = fsa.state || [];
  const ids = states.map((s) => s.id);
  const out = new Map();
  for (const s of states) out.set(s.id, []);
  for (const t of fsa.transition || []) if (out.has(t.from) && out.has(t.to)) out.get(t.from).push(t.to);
  const layer = new Map();
  const bfs = (root, base) => {
    const queue = [root];
    layer.set(root, base);
    while (queue.length) {
      const s = queue.shift();
      for (const n of out.get(s) || []) {
        if (!layer.has(n)) { layer.set(n, layer.get(s) + 1); queue.push(n); }
      }
    }
  };
  if (out.has(fsa.start)) bfs(fsa.start, 0);
  for (const id of ids) {
    if (!layer.has(id)) bfs(id, Math.max(-1, ...layer.values()) + 1);
  }
  const columns = [];
  for (const id of ids) {
    const l = layer.get(id);
    (columns[l] = columns[l] || []).push(id);
  }
  const tallest = Math.max(1, ...columns.filter(Boolean).map((c) => c.length));
  const pos = new Map();
  const dx = 190;
  const dy = 110;
  columns.forEach((col, l) => {
    if (!col) return;
    const offset = ((tallest - col.length) * dy) / 2;
    col.forEach((id, i) => pos.set(id, [80 + l * dx, 70 + offset + i * dy]));
  });
  const width = 160 + Math.max(0, columns.length - 1) * dx;
  const height = 140 + (tallest - 1) * dy;
  return { pos, width, height };
}

// Draws an FSA. opts: { current: state id to mark, errors: {states: Set, transitions: Set of
// indices}, onState(id), onTransition(index), className }.
function drawFsa(fsa, opts = {}) {
  const { pos, width, height } = fsaLayout(fsa);
  const marker = `arrow-${++fsaMarkerId}`;
  const svg = svgEl('svg', {
    class: `fsa ${opts.className || ''}`, viewBox: `0 0 ${width} ${height}`,
    width: Math.min(width, opts.maxWidth || width), role: 'img', 'aria-label': 'FSA diagram',
  });
  svg.append(svgEl('defs', {}, svgEl('marker', {
    id: marker, viewBox: '0 0 10 10', refX: 10, refY: 5, markerWidth: 7, markerHeight: 7, orient: 'auto-start-reverse',
  }, svgEl('path', { d: 'M0,0 L10,5 L0,10 z', class: 'arrowhead' }))));
  const r = 30;
  const pairs = new Map();
  (fsa.transition || []).forEach((t, i) => {
    const key = `${t.from}\u0000${t.to}`;
    if (!pairs.has(key)) pairs.set(key, []);
    pairs.get(key).push(i);
  });
  const edges = svgEl('g', { class: 'edges' });
  const labels = svgEl('g', { class: 'edge-labels' });
  (fsa.transition || []).forEach((t, i) => {
    const a = pos.get(t.from);
    const b = pos.get(t.to);
    if (!a || !b) return;
    const bad = opts.errors && opts.errors.transitions && opts.errors.transitions.has(i);
    const cls = `edge${bad ? ' invalid' : ''}`;
    const params = Object.entries(t.params || {}).map(([k, v]) => `${k}=${JSON.stringify(v)}`).join(', ');
    const title = svgEl('title', {}, `${i + 1}: ${t.from} -${t.trigger}-> ${t.to}${params ? ` {${params}}` : ''}`);
    let path;
    let lx;
    let ly;
    if (t.from === t.to) {
      const k = pairs.get(`${t.from}\u0000${t.to}`).indexOf(i);
      const h = 45 + k * 18;
      path = `M${a[0] - 12},${a[1] - r + 3} C${a[0] - 40},${a[1] - r - h} ${a[0] + 40},${a[1] - r - h} ${a[0] + 12},${a[1] - r + 3}`;
      lx = a[0];
      ly = a[1] - r - h * 0.75;
    } else {
      const same = pairs.get(`${t.from}\u0000${t.to}`);
      const back = pairs.get(`${t.to}\u0000${t.from}`) || [];
      const k = same.indexOf(i);
      let bend = (k - (same.length - 1) / 2) * 36;
      if (back.length) bend += 22;
      const vx = b[0] - a[0];
      const vy = b[1] - a[1];
      const len = Math.hypot(vx, vy) || 1;
      const nx = -vy / len;
      const ny = vx / len;
      // Edges spanning several columns or within one bow out so they do not cross the states between.
      if (Math.abs(vx) > 200 || Math.abs(vx) < 1) bend += Math.abs(vx) < 1 ? 60 : 40;
      const cx = (a[0] + b[0]) / 2 + nx * bend;
      const cy = (a[1] + b[1]) / 2 + ny * bend;
      const start = toward(a, [cx, cy], r);
      const end = toward(b, [cx, cy], r + 2);
      path = `M${start[0]},${start[1]} Q${cx},${cy} ${end[0]},${end[1]}`;
      lx = (start[0] + 2 * cx + end[0]) / 4;
      ly = (start[1] + 2 * cy + end[1]) / 4;
    }
    const p = svgEl('path', { d: path, class: cls, 'marker-end': `url(#${marker})`, dataset: { transition: i } }, title);
    if (opts.onTransition) p.addEventListener('click', () => opts.onTransition(i));
    edges.append(p);
    const label = svgEl('text', { x: lx, y: ly, class: `edge-label${bad ? ' invalid' : ''}`, 'text-anchor': 'middle', dataset: { transition: i } },
      short(t.trigger, 22), svgEl('title', {}, title.textContent));
    if (opts.onTransition) label.addEventListener('click', () => opts.onTransition(i));
    labels.append(label);
  });
  svg.append(edges);
  const nodes = svgEl('g', { class: 'states' });
  for (const s of fsa.state || []) {
    const [x, y] = pos.get(s.id);
    const bad = opts.errors && opts.errors.states && opts.errors.states.has(s.id);
    const g = svgEl('g', {
      class: `state${s.id === fsa.start ? ' start' : ''}${s.id === opts.current ? ' current' : ''}${bad ? ' invalid' : ''}`,
      dataset: { state: s.id },
    });
    if (s.id === fsa.start) g.append(svgEl('circle', { cx: x, cy: y, r: r + 5, class: 'start-ring' }));
    const params = Object.entries(s.params || {}).map(([k, v]) => `${k}=${JSON.stringify(v)}`).join(', ');
    g.append(svgEl('circle', { cx: x, cy: y, r }),
      svgEl('text', { x, y: y + 4, 'text-anchor': 'middle', class: 'state-id' }, short(s.id, 11)),
      svgEl('text', { x, y: y + r + 15, 'text-anchor': 'middle', class: 'state-behavior' }, short(s.behavior + (s.run ? ` \u25b8 ${s.run}` : ''), 26)),
      svgEl('title', {}, `${s.id}: ${s.behavior}${s.run ? ` runs ${s.run}` : ''}${params ? ` {${params}}` : ''}`));
    if (opts.onState) g.addEventListener('click', () => opts.onState(s.id));
    nodes.append(g);
  }
  svg.append(nodes, labels);
  return svg;
}

function toward(from, to, dist) {
  const vx = to[0] - from[0];
  const vy = to[1] - from[1];
  const len = Math.hypot(vx, vy) || 1;
  return [from[0] + (vx / len) * dist, from[1] + (vy / len) * dist];
}

function short(s, n) {
  s = String(s);
  return s.length > n ? `${s.slice(0, n - 1)}\u2026` : s;
}
