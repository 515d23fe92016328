// Strip charts on a 2D canvas: the last `span_s` seconds of one or two series, an optional limit
// line, autoscaled to what is visible (and to the limit, so that it is always on the chart).

const COLOURS = ['#4fc3f7', '#ffb74d'];
const LIMIT_COLOUR = '#e57373';

export class StripChart {
  constructor(canvas, spanS = 10, capacity = 1200) {
    this.canvas = canvas;
    this.spanS = spanS;
    this.capacity = capacity;
    this.t = [];
    this.series = [[], []];
    this.limit = null;
  }

  push(t, a, b) {
    if (this.t.length && t < this.t[this.t.length - 1]) this.clear();  // replay went back
    this.t.push(t);
    this.series[0].push(a);
    this.series[1].push(b);
    while (this.t.length > this.capacity || (this.t.length && this.t[0] < t - this.spanS)) {
      this.t.shift();
      this.series[0].shift();
      this.series[1].shift();
    }
  }

  clear() {
    this.t = [];
    this.series = [[], []];
  }

  draw() {
    const c = this.canvas;
    const w = c.clientWidth, h = c.clientHeight;
    if (c.width !== w || c.height !== h) { c.width = w; c.height = h; }
    const g = c.getContext('2d');
    g.clearRect(0, 0, w, h);
    if (!this.t.length) return;
    let max = 0;
    for (const s of this.series) for (const v of s) if (v !== null && Number.isFinite(v)) max = Math.max(max, Math.abs(v));
    if (this.limit !== null && Number.isFinite(this.limit)) max = Math.max(max, Math.abs(this.limit) * 1.1);
    if (max <= 0) max = 1;
    const signed = this.series.some(s => s.some(v => v !== null && v < 0));
    const y0 = signed ? h / 2 : h - 2;
    const scale = (signed ? h / 2 - 2 : h - 4) / max;
    const tEnd = this.t[this.t.length - 1];
    const x = t => w - ((tEnd - t) / this.spanS) * w;
    g.strokeStyle = '#2e343b';
    g.beginPath(); g.moveTo(0, y0); g.lineTo(w, y0); g.stroke();
    if (this.limit !== null && Number.isFinite(this.limit)) {
      g.strokeStyle = LIMIT_COLOUR;
      g.setLineDash([4, 3]);
      g.beginPath();
      g.moveTo(0, y0 - this.limit * scale); g.lineTo(w, y0 - this.limit * scale);
      if (signed) { g.moveTo(0, y0 + this.limit * scale); g.lineTo(w, y0 + this.limit * scale); }
      g.stroke();
      g.setLineDash([]);
    }
    this.series.forEach((s, k) => {
      if (!s.some(v => v !== null)) return;
      g.strokeStyle = COLOURS[k];
      g.beginPath();
      let started = false;
      for (let i = 0; i < s.length; ++i) {
        if (s[i] === null || !Number.isFinite(s[i])) { started = false; continue; }
        const px = x(this.t[i]), py = y0 - Math.max(-max, Math.min(max, s[i])) * scale;
        if (started) g.lineTo(px, py); else g.moveTo(px, py);
        started = true;
      }
      g.stroke();
    });
    g.fillStyle = '#8d98a5';
    g.font = '10px monospace';
    g.fillText(max.toPrecision(3), 2, 10);
  }
}
