// armada's page: the map, drawn in SVG from a built-in map's overlay (the mission area, land,
// named places, mines, a grid and a scale), north up, with layers the wizard draws on (tasks,
// robots, allocation lines, deployment points, the rehearsal's playback, its problems and
// complaints, and on top a zone being drawn).
'use strict';

const ROBOT_COLOURS = ['#1f77b4', '#d62728', '#2ca02c', '#9467bd', '#8c564b', '#e377c2', '#17becf', '#bcbd22',
  '#ff7f0e', '#393b79', '#637939', '#843c39'];

class MapView {
  constructor(svg) {
    this.svg = svg;
    this.width = 800;
    this.height = 800;
    this.layers = {};
    this.onclick = null;
    svg.addEventListener('click', (e) => {
      if (!this.onclick) return;
      if (e.target.closest && e.target.closest('.clickable')) return;
      this.onclick(this.fromEvent(e), e);
    });
  }

  // Map units to the SVG's: y grows north on the map, south on the screen.
  sx(p) { return p[0] - this.origin[0]; }
  sy(p) { return this.height - (p[1] - this.origin[1]); }
  at(p) { return [this.sx(p), this.sy(p)]; }

  fromEvent(e) {
    const pt = this.svg.createSVGPoint();
    pt.x = e.clientX; pt.y = e.clientY;
    const v = pt.matrixTransform(this.svg.getScreenCTM().inverse());
    return [Math.round((v.x + this.origin[0]) * 10) / 10, Math.round((this.height - v.y + this.origin[1]) * 10) / 10];
  }

  // The size of text and marks, in map units, so they read the same on any map.
  get unit() { return Math.max(this.width, this.height) / 100; }

  layer(name) {
    if (!this.layers[name]) {
      const g = svgEl('g', { class: `layer layer-${name}` });
      this.layers[name] = g;
      this.svg.append(g);
    }
    return this.layers[name];
  }

  clear(name) { this.layer(name).replaceChildren(); }

  // Draws a map document of GET /api/maps/{name} (or a rehearsal's map and mines).
  setMap(map, mines) {
    this.map = map;
    this.width = map.width;
    this.height = map.height;
    this.origin = [map.origin ? map.origin.x : 0, map.origin ? map.origin.y : 0];
    this.svg.setAttribute('viewBox', `0 0 ${this.width} ${this.height}`);
    this.svg.replaceChildren();
    this.layers = {};
    const u = this.unit;
    const base = this.layer('base');
    base.append(svgEl('rect', { x: 0, y: 0, width: this.width, height: this.height, class: 'water' }));
    const grid = svgEl('g', { class: 'grid' });
    for (let x = 100; x < this.width; x += 100) grid.append(svgEl('line', { x1: x, y1: 0, x2: x, y2: this.height }));
    for (let y = 100; y < this.height; y += 100) grid.append(svgEl('line', { x1: 0, y1: this.height - y, x2: this.width, y2: this.height - y }));
    base.append(grid);
    for (const land of map.land || []) {
      if (land.shape === 'box') {
        const a = this.at([land.min.x, land.min.y]);
        const b = this.at([land.max.x, land.max.y]);
        base.append(svgEl('rect', {
          class: 'land', x: Math.min(a[0], b[0]), y: Math.min(a[1], b[1]),
          width: Math.abs(b[0] - a[0]), height: Math.abs(b[1] - a[1]),
        }));
      } else if (land.corners) {
        base.append(svgEl('polygon', { class: 'land', points: land.corners.map((c) => this.at([c.x, c.y]).join(',')).join(' ') }));
      }
    }
    for (const pl of map.places || []) {
      const name = pl.name.replace(/\*$/, '');
      const [x, y] = this.at([pl.position.x, pl.position.y]);
      base.append(svgEl('g', { class: 'place' },
        svgEl('circle', { cx: x, cy: y, r: u * 0.5 }),
        svgEl('text', { x: x + u * 0.9, y: y - u * 0.6, 'font-size': u * 1.5 }, name)));
    }
    const mineLayer = this.layer('mines');
    for (const m of mines || []) {
      const [x, y] = this.at(m.position);
      mineLayer.append(svgEl('circle', { class: 'mine', cx: x, cy: y, r: u * 0.7, dataset: { id: m.id } },
        svgEl('title', {}, `${m.id} at ${fmt(m.position[0])}, ${fmt(m.position[1])}`)));
    }
    this.drawScale();
    for (const name of ['zones', 'lines', 'tasks', 'robots', 'deploy', 'play', 'notes', 'draw']) this.layer(name);
  }

  drawScale() {
    const u = this.unit;
    const len = 100;
    const x0 = u * 3;
    const y0 = this.height - u * 3;
    this.layer('base').append(svgEl('g', { class: 'scale' },
      svgEl('rect', { x: x0 - u, y: y0 - u * 3, width: len + 2 * u, height: u * 4.2, class: 'scale-bg' }),
      svgEl('line', { x1: x0, y1: y0, x2: x0 + len, y2: y0 }),
      svgEl('line', { x1: x0, y1: y0 - u * 0.6, x2: x0, y2: y0 + u * 0.6 }),
      svgEl('line', { x1: x0 + len, y1: y0 - u * 0.6, x2: x0 + len, y2: y0 + u * 0.6 }),
      svgEl('text', { x: x0 + len / 2, y: y0 - u * 0.9, 'font-size': u * 1.4, 'text-anchor': 'middle' }, `${len} m`),
      svgEl('text', { x: this.width - u * 2, y: u * 3, 'font-size': u * 1.6, 'text-anchor': 'end', class: 'north' }, `N \u2191  ${this.map.name} ${this.width} \u00d7 ${this.height}`)));
  }

  // A robot's mark: a triangle for a UAV, a boat for a USV, an ellipse for a UUV, a square
  // for a UGV; its id beside it.
  robotMark(robot, pos, colour, opts = {}) {
    const u = this.unit;
    const [x, y] = this.at(pos);
    const s = u * 1.3;
    let shape;
    switch (robot.vehicle) {
      case 'UAV': shape = svgEl('polygon', { points: `${x},${y - s} ${x + s},${y + s * 0.8} ${x - s},${y + s * 0.8}` }); break;
      case 'UUV': shape = svgEl('ellipse', { cx: x, cy: y, rx: s * 1.2, ry: s * 0.6 }); break;
      case 'UGV': shape = svgEl('rect', { x: x - s * 0.8, y: y - s * 0.8, width: s * 1.6, height: s * 1.6 }); break;
      default: shape = svgEl('path', { d: `M${x - s},${y - s * 0.4} L${x + s},${y - s * 0.4} L${x + s * 0.5},${y + s * 0.6} L${x - s * 0.5},${y + s * 0.6} Z` });
    }
    shape.setAttribute('fill', colour);
    const g = svgEl('g', { class: `robot ${opts.class || ''}`, dataset: { robot: robot.id } }, shape,
      svgEl('text', { x: x + s * 1.3, y: y + s * 0.4, 'font-size': u * 1.5 }, opts.label || robot.id));
    if (opts.title) g.append(svgEl('title', {}, opts.title));
    return g;
  }
}

function colourOf(index) { return ROBOT_COLOURS[index % ROBOT_COLOURS.length]; }
