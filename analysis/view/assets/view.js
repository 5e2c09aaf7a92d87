/* abm view: replays one recorded run of the swarm in a canvas, from its motion segments.
 *
 * Self-contained: the data is the JSON of <script id="abm-data">, one *chunk* (see
 * analysis/view/encode.py). The model ingests chunks with Model.append: in live mode
 * (abm run --live, the chunk's "live" field) the page fetches the chunks of the run being
 * simulated as they come (segments and events appended in time order) and sends its
 * pause and speed to the simulation (analysis/view/live.py, analysis/serve.py).
 *
 * Any number of sources (A..L), drawn where they are at each instant (meta.source_epochs),
 * robots and words in their source's colour, failed robots hollow and crossed.
 *
 * Positions are exact closed forms of the segments, evaluated at the display's frame
 * rate: straight: (x0, y0) + v (t - t0) (cos h0, sin h0); rotate: (x0, y0), heading
 * h0 + rate (t - t0).
 *
 * window.abmView exposes the state for tests and scripts: setTime, play, pause, step,
 * the world-to-pixel transform, and the positions drawn in the last frame.
 */
(function () {
  "use strict";

  // one colour per source A..L (A and B: the paper's), none of them the uncommitted grey
  var PALETTE = ["#1b9e77", "#d95f02", "#7570b3", "#e7298a", "#66a61e", "#e6ab02", "#a6761d",
    "#1f78b4", "#e31a1c", "#6a3d9a", "#17becf", "#fb9a99"];
  var STATE_COLOURS = ["#8c8c8c"].concat(PALETTE); // U, A, B, ..., L
  var STATE_NAMES = ["U"].concat(PALETTE.map(function (_, k) { return String.fromCharCode(65 + k); }));
  var WORD_INK = { A: "#0b6b4f", B: "#a34500" }; // darker ink for labels; others: darkened
  STATE_NAMES.slice(3).forEach(function (name, k) { WORD_INK[name] = shade(PALETTE[k + 2], 0.7); });
  var GAME_COLOURS = { 1: "#3b5bdb", 2: "#c2255c", 3: "#7048e8", 4: "#1098ad", 5: "#e8590c" };
  var GAME_NAMES = { 1: "success", 2: "failure", 3: "created", 4: "merge_success",
    5: "merge_failure" };
  var AREA_FILL = ["rgba(60,60,60,0.13)"].concat(PALETTE.map(function (c) { return rgba(c, 0.16); }));
  var AREA_EDGE = ["#555555"].concat(PALETTE);
  var FAILED_INK = "#333333";

  function rgb(hex) {
    var v = parseInt(hex.slice(1), 16);
    return [(v >> 16) & 255, (v >> 8) & 255, v & 255];
  }
  function rgba(hex, alpha) { return "rgba(" + rgb(hex).join(",") + "," + alpha + ")"; }
  function shade(hex, f) {
    return "#" + rgb(hex).map(function (c) {
      return ("0" + Math.round(c * f).toString(16)).slice(-2);
    }).join("");
  }
  var TYPES = { int8: Int8Array, uint8: Uint8Array, int16: Int16Array, uint16: Uint16Array,
    int32: Int32Array, uint32: Uint32Array, float32: Float32Array, float64: Float64Array };

  // ------------------------------------------------------------------ decoding
  function base64Bytes(text) {
    var bin = atob(text), n = bin.length, out = new Uint8Array(n);
    for (var i = 0; i < n; i++) out[i] = bin.charCodeAt(i);
    return out;
  }

  function inflate(bytes) {
    if (typeof DecompressionStream === "undefined") {
      return Promise.reject(new Error("this browser lacks DecompressionStream " +
        "(Chrome 80, Firefox 113, Safari 16.4 or later is needed)"));
    }
    var stream = new Blob([bytes]).stream().pipeThrough(new DecompressionStream("deflate"));
    return new Response(stream).arrayBuffer().then(function (b) { return new Uint8Array(b); });
  }

  function decodeColumn(blob, n, col) {
    var T = TYPES[col.dtype], size = T.BYTES_PER_ELEMENT;
    var bytes = blob.subarray(col.offset, col.offset + col.bytes);
    var aligned = new Uint8Array(n * size);
    if (col.shuffle) {
      for (var b = 0; b < size; b++) {
        var plane = b * n;
        for (var i = 0; i < n; i++) aligned[i * size + b] = bytes[plane + i];
      }
    } else {
      aligned.set(bytes);
    }
    var ints = new T(aligned.buffer), out = new Float64Array(n);
    var scale = col.scale, hasNull = col.null !== undefined, nul = col.null, acc = 0;
    for (var k = 0; k < n; k++) {
      var v = ints[k];
      if (col.delta) { acc += v; v = acc; }
      out[k] = hasNull && v === nul ? NaN : v * scale;
    }
    return out;
  }

  /** A chunk's tables as {name: {n, cols: {column: Float64Array}}}. */
  function decodeChunk(chunk) {
    var raw = base64Bytes(chunk.blob);
    var ready = chunk.codec === "deflate" ? inflate(raw)
      : chunk.codec === "raw" ? Promise.resolve(raw)
        : Promise.reject(new Error("unknown codec " + chunk.codec));
    return ready.then(function (blob) {
      var tables = {};
      Object.keys(chunk.tables).forEach(function (name) {
        var spec = chunk.tables[name], cols = {};
        Object.keys(spec.columns).forEach(function (c) {
          cols[c] = decodeColumn(blob, spec.n, spec.columns[c]);
        });
        tables[name] = { n: spec.n, cols: cols };
      });
      return tables;
    });
  }

  // first index i in [lo, hi) with a[i] > x (a sorted)
  function upper(a, x, lo, hi) {
    while (lo < hi) {
      var mid = (lo + hi) >>> 1;
      if (a[mid] <= x) lo = mid + 1; else hi = mid;
    }
    return lo;
  }

  // ------------------------------------------------------------------ the data model
  /** Columns that grow at the end (events in time order). */
  function Table(names) {
    this.n = 0;
    this.cap = 0;
    this.names = names;
    this.c = {};
    for (var i = 0; i < names.length; i++) this.c[names[i]] = new Float64Array(0);
  }
  Table.prototype.append = function (part) {
    if (!part || part.n === 0) return;
    var need = this.n + part.n;
    if (need > this.cap) {
      var cap = Math.max(need, 2 * this.cap, 64);
      for (var i = 0; i < this.names.length; i++) {
        var name = this.names[i], grown = new Float64Array(cap);
        grown.set(this.c[name].subarray(0, this.n));
        this.c[name] = grown;
      }
      this.cap = cap;
    }
    for (var j = 0; j < this.names.length; j++) {
      var src = part.cols[this.names[j]];
      if (src) this.c[this.names[j]].set(src, this.n);
      else this.c[this.names[j]].fill(NaN, this.n, need); // not in this chunk
    }
    this.n = need;
  };

  /** One robot's segments, in time order; a cursor makes sequential lookups O(1). */
  function Track() {
    this.n = 0;
    this.cap = 0;
    this.cursor = 0;
    this.cols = ["t0", "t1", "x0", "y0", "h0", "rate", "ks"];
    for (var i = 0; i < this.cols.length; i++) this[this.cols[i]] = new Float64Array(0);
  }
  Track.prototype.reserve = function (extra) {
    var need = this.n + extra;
    if (need <= this.cap) return;
    var cap = Math.max(need, 2 * this.cap, 64);
    for (var i = 0; i < this.cols.length; i++) {
      var grown = new Float64Array(cap);
      grown.set(this[this.cols[i]].subarray(0, this.n));
      this[this.cols[i]] = grown;
    }
    this.cap = cap;
  };
  Track.prototype.push = function (t0, t1, x0, y0, h0, rate, ks) {
    var k = this.n;
    if (k > 0 && isNaN(t1) === false && this.t1[k - 1] === Infinity) this.t1[k - 1] = t0;
    if (isNaN(t1)) { // implied by the next segment's start
      if (k > 0) this.t1[k - 1] = t0;
      t1 = Infinity;
    }
    this.t0[k] = t0; this.t1[k] = t1; this.x0[k] = x0; this.y0[k] = y0;
    this.h0[k] = h0; this.rate[k] = rate; this.ks[k] = ks;
    this.n = k + 1;
  };
  /** The segment in force at t: the last one with t0 <= t (the first before it). */
  Track.prototype.index = function (t) {
    var n = this.n, t0 = this.t0, k = Math.min(this.cursor, n - 1);
    if (t >= t0[k]) {
      var steps = 0;
      while (k + 1 < n && t0[k + 1] <= t) {
        k++;
        if (++steps > 24) { k = upper(t0, t, k, n) - 1; break; }
      }
    } else {
      k = Math.max(0, upper(t0, t, 0, k) - 1);
    }
    this.cursor = k;
    return k;
  };
  /** Pose at t into out {x, y, h, state}. */
  Track.prototype.pose = function (t, v, out) {
    if (this.n === 0) { // no segment yet (a live run's first instants)
      out.x = NaN; out.y = NaN; out.h = 0; out.state = 0;
      return out;
    }
    var k = this.index(t), t0 = this.t0[k], t1 = this.t1[k];
    var tt = t < t0 ? t0 : (t > t1 ? t1 : t), ks = this.ks[k], h0 = this.h0[k];
    if (ks & 1) { // rotate in place
      out.x = this.x0[k];
      out.y = this.y0[k];
      out.h = h0 + this.rate[k] * (tt - t0);
    } else { // straight at speed v
      var d = v * (tt - t0);
      out.x = this.x0[k] + d * Math.cos(h0);
      out.y = this.y0[k] + d * Math.sin(h0);
      out.h = h0;
    }
    out.state = ks >> 1;
    return out;
  };

  /** Proximity intervals, indexed by time buckets so that any instant is cheap. */
  function ContactIndex(bucket) {
    this.bucket = bucket;
    this.buckets = [];
  }
  ContactIndex.prototype.add = function (id, ts, te) {
    var b0 = Math.floor(ts / this.bucket), b1 = Math.floor(te / this.bucket);
    for (var b = b0; b <= b1; b++) (this.buckets[b] || (this.buckets[b] = [])).push(id);
  };
  ContactIndex.prototype.at = function (t) {
    return this.buckets[Math.floor(t / this.bucket)] || [];
  };

  function Model() {
    this.meta = null;
    this.words = {}; // word -> {source, creator, t}
    this.tracks = [];
    this.ends = [];
    this.ev = new Table(["t", "a", "b", "w", "op"]);
    this.cat = new Table(["t", "robot", "id", "event", "x", "y", "r", "src", "w"]);
    this.com = new Table(["t", "robot", "state", "cause"]);
    this.con = new Table(["ts", "dur", "i", "j"]);
    this.snap = null; // its columns follow the run's number of sources (first chunk)
    this.failT = []; // per robot: the instant it failed (Infinity: never)
    this.failList = []; // [t, robot] of the failures, in time order
    this.contacts = new ContactIndex(5.0);
    this.hasContacts = false;
    this.tEnd = 0;
    this.listeners = [];
  }
  /** Ingest one chunk: segments per robot, events at the end of their tables. */
  Model.prototype.append = function (chunk) {
    var self = this;
    return decodeChunk(chunk).then(function (tables) {
      if (chunk.meta) self.setMeta(chunk.meta);
      var n = self.meta.n_robots;
      while (self.tracks.length < n) self.tracks.push(new Track());
      while (self.failT.length < n) self.failT.push(Infinity);
      var newFailures = false;
      (chunk.failed || []).forEach(function (f) {
        if (f[1] < self.failT[f[0]]) { self.failT[f[0]] = f[1]; newFailures = true; }
      });
      if (newFailures) { // (t, robot) in time order: the replays drop failed robots
        self.failList = [];
        self.failT.forEach(function (t, r) { if (t < Infinity) self.failList.push([t, r]); });
        self.failList.sort(function (a, b) { return a[0] - b[0] || a[1] - b[1]; });
      }
      (chunk.words || []).forEach(function (w) {
        self.words[w[0]] = { source: w[1], creator: w[2], t: w[3] };
      });
      var seg = tables.seg;
      if (seg) {
        var c = seg.cols, counts = new Array(n).fill(0), i;
        for (i = 0; i < seg.n; i++) counts[c.robot[i]]++;
        for (i = 0; i < n; i++) self.tracks[i].reserve(counts[i]);
        var t1 = c.t1;
        for (i = 0; i < seg.n; i++) {
          self.tracks[c.robot[i]].push(c.t0[i], t1 ? t1[i] : NaN, c.x0[i], c.y0[i],
            c.h0[i], c.rate[i], c.ks[i]);
        }
      }
      (chunk.ends || []).forEach(function (t, r) {
        if (t === null) return; // no segment of this robot in the chunk
        var tr = self.tracks[r];
        self.ends[r] = t;
        // the record reaches t: the last segment lasts until then (a live chunk extends
        // the one the previous chunk cut at its end)
        var last = tr.n - 1;
        if (tr.n && (tr.t1[last] === Infinity || t > tr.t1[last])) {
          tr.t1[last] = Math.max(t, tr.t0[last]);
        }
      });
      ["ev", "cat", "com", "snap"].forEach(function (name) { self[name].append(tables[name]); });
      if (tables.con) {
        var first = self.con.n;
        self.con.append(tables.con);
        var cc = self.con.c;
        for (var k = first; k < self.con.n; k++) self.contacts.add(k, cc.ts[k], cc.ts[k] + cc.dur[k]);
        self.hasContacts = true;
      }
      var tEnd = self.meta.t_end || 0;
      self.ends.forEach(function (t) { if (t > tEnd) tEnd = t; });
      if (chunk.t_end !== undefined && chunk.t_end > tEnd) tEnd = chunk.t_end;
      self.tEnd = tEnd;
      self.listeners.forEach(function (f) { f(self); });
      return self;
    });
  };

  /** The run's description; the sources' epochs (the paper's two when absent). */
  Model.prototype.setMeta = function (meta) {
    this.meta = meta;
    var d = meta.source_distance, R = meta.area_radius;
    this.epochs = meta.source_epochs ||
      [{ t: 0, sources: [[-d, 0, R, true], [d, 0, R, true]] }];
    this.K = this.epochs[0].sources.length;
    if (!this.snap) {
      var names = ["t", "n_a", "n_b", "n_u", "n_words", "n_cat", "n_failed"];
      for (var k = 1; k <= this.K; k++) names.push("n_" + k, "s_" + k);
      this.snap = new Table(names);
    }
    this.capacity = meta.source_capacity === null || meta.source_capacity === undefined
      ? Infinity : meta.source_capacity;
    this.failures = (meta.failure_fraction || 0) > 0 || (meta.failure_rate || 0) > 0;
  };
  /** The sources at t: [[x, y, radius, present], ...] of the epoch in force. */
  Model.prototype.sourcesAt = function (t) {
    var e = this.epochs, k = 0;
    while (k + 1 < e.length && e[k + 1].t <= t) k++;
    return e[k].sources;
  };
  /** Committed robots of source k (1..K) in snapshot row i. */
  Model.prototype.snapCount = function (i, k) {
    var c = this.snap.c, v = c["n_" + k][i];
    if (isNaN(v) && k <= 2) v = c[k === 1 ? "n_a" : "n_b"][i]; // the paper's runs
    return v;
  };
  /** The last snapshot row at or before t (-1: none). */
  Model.prototype.snapAt = function (t) { return upper(this.snap.c.t, t, 0, this.snap.n) - 1; };

  // ------------------------------------------------------------------ replays
  /** Replay events (times[0..n)) and failures up to t: a failed robot leaves the game,
   * its inventory dropped, after every event of its instant (docs/model.md §16.4). */
  function seekReplay(rep, times, n, t) {
    var fails = rep.m.failList, target = upper(times, t, 0, n), fTarget = 0;
    while (fTarget < fails.length && fails[fTarget][0] <= t) fTarget++;
    if (target < rep.k || fTarget < rep.f) rep.reset();
    while (rep.k < target || rep.f < fTarget) {
      if (rep.f < fTarget && (rep.k >= target || times[rep.k] > fails[rep.f][0])) {
        rep.dropRobot(fails[rep.f++][1]);
      } else {
        rep.apply(rep.k++);
      }
    }
  }

  /** Naming games: every robot's inventory at the cursor, replayed from the ev table. */
  function NamingReplay(model) { this.m = model; this.reset(); }
  NamingReplay.prototype.reset = function () {
    var n = this.m.meta.n_robots;
    this.k = 0;
    this.f = 0;
    this.inv = [];
    for (var i = 0; i < n; i++) this.inv.push(new Set());
    this.holders = new Map();
    this.present = 0;
  };
  NamingReplay.prototype.add = function (r, w) {
    var inv = this.inv[r];
    if (inv.has(w)) return;
    inv.add(w);
    var h = (this.holders.get(w) || 0) + 1;
    this.holders.set(w, h);
    if (h === 1) this.present++;
  };
  NamingReplay.prototype.drop = function (r, w) {
    this.inv[r].delete(w);
    var h = this.holders.get(w) - 1;
    if (h > 0) this.holders.set(w, h);
    else { this.holders.delete(w); this.present--; }
  };
  NamingReplay.prototype.apply = function (i) {
    var c = this.m.ev.c, op = c.op[i], r = c.b[i], w = c.w[i], self = this;
    if (op === 1) { // success: the hearer's inventory collapses to the word
      Array.from(this.inv[r]).forEach(function (o) { if (o !== w) self.drop(r, o); });
      this.add(r, w);
    } else if (op === 0 || op === 2) { // created by the robot, or heard and added
      this.add(r, w);
    }
  };
  NamingReplay.prototype.dropRobot = function (r) {
    var self = this;
    Array.from(this.inv[r]).forEach(function (w) { self.drop(r, w); });
  };
  NamingReplay.prototype.seek = function (t) { seekReplay(this, this.m.ev.c.t, this.m.ev.n, t); };
  NamingReplay.prototype.label = function (r) {
    var inv = this.inv[r];
    if (!inv.size) return null;
    var lo = Infinity;
    inv.forEach(function (w) { if (w < lo) lo = w; });
    return { text: inv.size === 1 ? String(lo) : lo + "+" + (inv.size - 1), word: lo };
  };

  /** Category game: every category's disc and words, replayed from the cat table. */
  function CategoryReplay(model) { this.m = model; this.reset(); }
  CategoryReplay.prototype.reset = function () {
    var n = this.m.meta.n_robots;
    this.k = 0;
    this.f = 0;
    this.cats = new Map();
    this.byRobot = [];
    for (var i = 0; i < n; i++) this.byRobot.push(new Set());
    this.holders = new Map();
    this.present = 0;
    this.pending = [];
    this.count = 0;
  };
  CategoryReplay.prototype.hold = function (w, sign) {
    var h = (this.holders.get(w) || 0) + sign;
    if (h > 0) {
      if (sign > 0 && h === 1) this.present++;
      this.holders.set(w, h);
    } else { this.holders.delete(w); this.present--; }
  };
  CategoryReplay.prototype.addWord = function (cat, w) {
    if (isNaN(w) || cat.words.has(w)) return;
    cat.words.add(w);
    this.hold(w, +1);
  };
  CategoryReplay.prototype.apply = function (i) {
    var c = this.m.cat.c, ev = c.event[i], id = c.id[i], r = c.robot[i], w = c.w[i];
    var cat = this.cats.get(id), self = this;
    if (ev === 0 || ev === 1) { // created on source entry / by a hearer
      cat = { id: id, robot: r, x: c.x[i], y: c.y[i], r: c.r[i], src: c.src[i], words: new Set() };
      this.cats.set(id, cat);
      this.byRobot[r].add(id);
      this.count++;
      this.addWord(cat, w);
      return;
    }
    if (!cat) return;
    if (ev === 3) { // absorbed by a merge: its words go to the surviving category
      this.cats.delete(id);
      this.byRobot[cat.robot].delete(id);
      this.count--;
      cat.words.forEach(function (o) { self.hold(o, -1); self.pending.push(o); });
    } else if (ev === 2) { // merged: the new disc, the union of the inventories
      cat.x = c.x[i]; cat.y = c.y[i]; cat.r = c.r[i]; cat.src = c.src[i];
      this.pending.forEach(function (o) { self.addWord(cat, o); });
      this.pending = [];
    } else if (ev === 4) {
      this.addWord(cat, w);
    } else if (ev === 5) { // collapsed to the word
      Array.from(cat.words).forEach(function (o) {
        if (o !== w) { cat.words.delete(o); self.hold(o, -1); }
      });
      this.addWord(cat, w);
    }
  };
  CategoryReplay.prototype.dropRobot = function (r) {
    var self = this;
    this.byRobot[r].forEach(function (id) {
      var cat = self.cats.get(id);
      cat.words.forEach(function (w) { self.hold(w, -1); });
      self.cats.delete(id);
      self.count--;
    });
    this.byRobot[r].clear();
  };
  CategoryReplay.prototype.seek = function (t) { seekReplay(this, this.m.cat.c.t, this.m.cat.n, t); };
  CategoryReplay.prototype.label = function (r) {
    var k = this.byRobot[r].size;
    return k ? { text: k + "c", word: null } : null;
  };

  // ------------------------------------------------------------------ the view
  function $(id) { return document.getElementById(id); }

  // text of an element, touched only when it changes (no layout work in steady frames)
  var shownText = {};
  function setText(id, value) {
    value = String(value);
    if (shownText[id] !== value) { shownText[id] = value; $(id).textContent = value; }
  }

  function fmt(x, digits) {
    if (x === null || x === undefined) return "-";
    return typeof x === "number" ? (Number.isInteger(x) ? String(x) : x.toFixed(digits)) : String(x);
  }

  function View(model) {
    this.m = model;
    this.t = 0;
    this.playing = false;
    this.speed = 20;
    this.stepSize = 1;
    this.dirty = true;
    this.selected = -1;
    this.frame = 0;
    this.canvas = $("arena");
    this.ctx = this.canvas.getContext("2d");
    this.chart = $("chart");
    this.cctx = this.chart.getContext("2d");
    this.show = {};
    this.transform = { scale: 1, cx: 0, cy: 0, width: 0, height: 0, dpr: 1 };
    this.last = { t: NaN, frame: 0, x: [], y: [], px: [], py: [], state: [], label: [], ink: [] };
    this.stats = { frames: 0, drawn: 0, drawMs: 0, firstFrameMs: null, decodeMs: null };
    this.pose = { x: 0, y: 0, h: 0, state: 0 };
  }

  View.prototype.start = function () {
    var m = this.m, meta = m.meta, self = this;
    this.replay = meta.game === "category" ? new CategoryReplay(m)
      : (meta.game === "classic" || meta.game === "spatial") ? new NamingReplay(m) : null;
    this.t = Math.min(meta.t_warmup || 0, m.tEnd);
    var n = meta.n_robots;
    this.px = new Float64Array(n); this.py = new Float64Array(n);
    this.wx = new Float64Array(n); this.wy = new Float64Array(n); this.wh = new Float64Array(n);
    this.st = new Int8Array(n);
    this.failed = new Uint8Array(n);
    this.shownAbsent = [];
    this.header();
    this.bind();
    this.resize();
    this.fit();
    m.listeners.push(function () { self.onData(); });
    this.onData();
    requestAnimationFrame(function loop(now) { self.tick(now); requestAnimationFrame(loop); });
  };

  View.prototype.header = function () {
    var meta = this.m.meta;
    var title = "run " + meta.run_id + " \u2014 " + meta.experiment + ", game " + meta.game +
      ", P\u03c3 = " + fmt(meta.p_sigma, 3) + (meta.game !== "none" ? ", P_s = " + fmt(meta.p_s, 4) : "");
    $("title").textContent = title;
    document.title = "abm view: run " + meta.run_id;
    var parts = [meta.n_robots + " robots", "seed " + meta.seed, "t_end = " + fmt(meta.t_end, 1) + " s"];
    if (meta.status === "running") { // a live run, before its end
      parts = [meta.n_robots + " robots", "seed " + meta.seed, "t_max = " + fmt(meta.t_max, 1) + " s"];
      if (meta.custom_sources) parts.push(this.m.K + " sources" + this.sourceChanges());
    } else if (!meta.custom_sources) {
      parts.push("|P_A| / |P_B| / |P_U| at the end: " + meta.n_a_end + " / " + meta.n_b_end + " / " +
        meta.n_u_end);
    } else {
      parts.push(this.m.K + " sources" + this.sourceChanges());
      var last = this.m.snap.n - 1;
      if (last >= 0) {
        var ends = [];
        for (var k = 1; k <= this.m.K; k++) {
          var nk = this.m.snapCount(last, k);
          if (nk > 0) ends.push(STATE_NAMES[k] + " " + nk);
        }
        ends.push("U " + this.m.snap.c.n_u[last]);
        parts.push("at the end: " + ends.join(", "));
      }
    }
    if (meta.status === "running") {
      parts.push("simulated while shown");
    } else if (meta.game === "classic" || meta.game === "spatial") {
      parts.push(meta.converged ? "converged at t* = " + fmt(meta.t_conv, 1) + " s on word " +
        meta.w_f + " (" + meta.w_f_source + "), class " + meta["class"] : "not converged");
    } else if (meta.game === "category") {
      parts.push("r0 = " + meta.r0, meta.converged ? "words converged at " + fmt(meta.t_word_conv, 1) + " s"
        : "not converged");
    }
    $("subtitle").textContent = parts.join(" \u00b7 ");
    var legend = "<i style='background:" + STATE_COLOURS[0] + "'></i>uncommitted (U)";
    for (var s = 1; s <= this.m.K; s++) {
      legend += "<i style='background:" + STATE_COLOURS[s] + "'></i>committed to " + STATE_NAMES[s];
    }
    if (this.m.failures) legend += "<i class='failed'></i>failed";
    legend += " &nbsp; lines: games speaker \u2192 hearer (" +
      Object.keys(GAME_NAMES).filter(function (k) {
        return meta.game === "category" || k <= 2;
      }).map(function (k) {
        return "<span style='color:" + GAME_COLOURS[k] + "'>" + GAME_NAMES[k] + "</span>";
      }).join(", ") + ")";
    if (meta.game === "classic" || meta.game === "spatial") {
      legend += " &nbsp; labels: the robot's smallest word (+ how many more), coloured by the " +
        "word's source";
    } else if (meta.game === "category") {
      legend += " &nbsp; labels: number of categories; discs: categories (click a robot)";
    }
    if (meta.game === "none") legend = legend.split(" &nbsp; lines:")[0];
    $("legend").innerHTML = legend;
    // only the switches and counters that this run has something for
    var hide = function (id) { $(id).style.display = "none"; };
    if (meta.game !== "category") hide("cat-counter");
    if (meta.game !== "category") $("show-categories").parentNode.style.display = "none";
    if (meta.game === "none") {
      $("show-games").parentNode.style.display = "none";
      $("show-labels").parentNode.style.display = "none";
      $("n-words").parentNode.style.display = "none";
    }
    if (!this.m.hasContacts) $("show-contacts").parentNode.style.display = "none";
    this.counters();
  };

  /** "; B removed at 600 s, D added at 700 s": the sources' events, from the epochs. */
  View.prototype.sourceChanges = function () {
    var e = this.m.epochs, out = [];
    var seen = e[0].sources.map(function (s) { return s[3]; });
    for (var i = 1; i < e.length; i++) {
      for (var k = 0; k < this.m.K; k++) {
        var a = e[i - 1].sources[k], b = e[i].sources[k], what = null;
        if (a[3] && !b[3]) what = "removed";
        else if (!a[3] && b[3]) what = seen[k] ? "back" : "added";
        else if (b[3] && (a[0] !== b[0] || a[1] !== b[1] || a[2] !== b[2])) what = "moved";
        seen[k] = seen[k] || b[3];
        if (what) out.push(STATE_NAMES[k + 1] + " " + what + " at " + fmt(e[i].t, 1) + " s");
      }
    }
    return out.length ? " (" + out.join(", ") + ")" : "";
  };

  /** One counter per source (|P_A| ... with the stock when sources deplete), failed robots. */
  View.prototype.counters = function () {
    var box = $("source-counters"), m = this.m, html = "";
    for (var k = 1; k <= m.K; k++) {
      html += "<span class='c' id='src-" + k + "' style='border-color:" + STATE_COLOURS[k] +
        "'>|P<sub>" + STATE_NAMES[k] + "</sub>| <b id='n-src-" + k + "'>-</b>" +
        (m.capacity < Infinity ? " <small>stock <b id='stock-" + k + "'>-</b></small>" : "") +
        "</span>";
    }
    box.innerHTML = html;
    $("failed-counter").style.display = m.failures ? "" : "none";
  };

  View.prototype.bind = function () {
    var self = this;
    $("play").addEventListener("click", function () { self.toggle(); });
    $("step").addEventListener("click", function () { self.step(1); });
    $("back").addEventListener("click", function () { self.step(-1); });
    $("speed").addEventListener("change", function (e) { self.setSpeed(e.target.value); });
    $("to-live").addEventListener("click", function () { self.setTime(self.m.tEnd); self.follow = true; });
    $("stepsize").addEventListener("change", function (e) { self.stepSize = Number(e.target.value); });
    $("slider").addEventListener("input", function (e) { self.setTime(Number(e.target.value)); });
    ["range", "contacts", "games", "labels", "categories"].forEach(function (name) {
      var box = $("show-" + name);
      self.show[name] = box.checked;
      box.addEventListener("change", function () { self.show[name] = box.checked; self.dirty = true; });
    });
    document.addEventListener("keydown", function (e) {
      if (e.target && e.target.tagName === "SELECT") return;
      if (e.key === " ") { self.toggle(); e.preventDefault(); }
      else if (e.key === "ArrowRight") { self.step(1); e.preventDefault(); }
      else if (e.key === "ArrowLeft") { self.step(-1); e.preventDefault(); }
    });
    window.addEventListener("resize", function () { self.resize(); });
    var c = this.canvas, drag = null;
    c.addEventListener("wheel", function (e) {
      e.preventDefault();
      var rect = c.getBoundingClientRect(), tr = self.transform;
      var mx = e.clientX - rect.left, my = e.clientY - rect.top;
      var wx = tr.cx + (mx - tr.width / 2) / tr.scale, wy = tr.cy - (my - tr.height / 2) / tr.scale;
      tr.scale *= Math.exp(-e.deltaY * 0.0015);
      tr.cx = wx - (mx - tr.width / 2) / tr.scale;
      tr.cy = wy + (my - tr.height / 2) / tr.scale;
      self.dirty = true;
    }, { passive: false });
    c.addEventListener("mousedown", function (e) {
      drag = { x: e.clientX, y: e.clientY, cx: self.transform.cx, cy: self.transform.cy, moved: false };
    });
    window.addEventListener("mousemove", function (e) {
      if (!drag) return;
      var dx = e.clientX - drag.x, dy = e.clientY - drag.y;
      if (Math.abs(dx) + Math.abs(dy) > 3) drag.moved = true;
      if (drag.moved) {
        self.transform.cx = drag.cx - dx / self.transform.scale;
        self.transform.cy = drag.cy + dy / self.transform.scale;
        self.dirty = true;
      }
    });
    window.addEventListener("mouseup", function (e) {
      if (drag && !drag.moved && e.target === c) self.pick(e);
      drag = null;
    });
    c.addEventListener("dblclick", function () { self.fit(); });
    this.chart.addEventListener("click", function (e) {
      var rect = self.chart.getBoundingClientRect(), g = self.chartGeometry;
      if (!g) return;
      var t = g.t0 + (e.clientX - rect.left - g.left) / g.w * (g.t1 - g.t0);
      self.setTime(Math.max(0, Math.min(self.m.tEnd, t)));
    });
  };

  View.prototype.pick = function (e) {
    var rect = this.canvas.getBoundingClientRect();
    var mx = e.clientX - rect.left, my = e.clientY - rect.top, best = -1, bestD = 100;
    for (var r = 0; r < this.px.length; r++) {
      var d = (this.px[r] - mx) * (this.px[r] - mx) + (this.py[r] - my) * (this.py[r] - my);
      if (d < bestD) { bestD = d; best = r; }
    }
    this.selected = best;
    this.dirty = true;
  };

  View.prototype.resize = function () {
    var dpr = window.devicePixelRatio || 1, width = this.canvas.clientWidth || 1000;
    var ratio = 0.45;
    if (this.m.meta.custom_sources) { // sources off the x axis: a taller arena
      var b = this.bounds();
      ratio = Math.max(0.45, Math.min(0.75, (b[3] - b[2]) / (b[1] - b[0])));
    }
    var height = Math.round(width * ratio);
    var old = this.transform.width;
    this.canvas.style.height = height + "px";
    this.canvas.width = Math.round(width * dpr);
    this.canvas.height = Math.round(height * dpr);
    var cw = this.chart.clientWidth || width, ch = 150;
    this.chart.style.height = ch + "px";
    this.chart.width = Math.round(cw * dpr);
    this.chart.height = Math.round(ch * dpr);
    this.transform.width = width;
    this.transform.height = height;
    this.transform.dpr = dpr;
    if (old) this.transform.scale *= width / old;
    this.chartCache = null;
    this.dirty = true;
  };

  /** The nest and every source (at any time of the run) with a margin. */
  View.prototype.bounds = function () {
    var meta = this.m.meta, R = meta.area_radius, b = [-R, R, -R, R];
    this.m.epochs.forEach(function (e) {
      e.sources.forEach(function (s) {
        b[0] = Math.min(b[0], s[0] - s[2]); b[1] = Math.max(b[1], s[0] + s[2]);
        b[2] = Math.min(b[2], s[1] - s[2]); b[3] = Math.max(b[3], s[1] + s[2]);
      });
    });
    var margin = 0.6;
    return [b[0] - margin, b[1] + margin, b[2] - margin, b[3] + margin];
  };

  /** The arena to scale: nest and sources with a margin, centred. */
  View.prototype.fit = function () {
    var meta = this.m.meta, tr = this.transform;
    if (!meta.custom_sources) { // the paper's A and B: as the page always drew them
      var span = meta.source_distance + meta.area_radius + 0.9;
      tr.scale = tr.width / (2 * span);
      tr.cx = 0;
      tr.cy = 0;
    } else {
      var b = this.bounds();
      tr.scale = Math.min(tr.width / (b[1] - b[0]), tr.height / (b[3] - b[2]));
      tr.cx = (b[0] + b[1]) / 2;
      tr.cy = (b[2] + b[3]) / 2;
    }
    this.dirty = true;
  };

  View.prototype.toPixel = function (x, y) {
    var tr = this.transform;
    return [tr.width / 2 + (x - tr.cx) * tr.scale, tr.height / 2 - (y - tr.cy) * tr.scale];
  };

  View.prototype.onData = function () {
    var slider = $("slider");
    slider.max = String(this.m.tEnd);
    slider.value = String(this.t);
    this.chartCache = null; // (the replays go on: appended events come later in time)
    if (this.shownMeta !== this.m.meta) { // a live run's last chunk: its final description
      this.shownMeta = this.m.meta;
      this.header();
    }
    this.dirty = true;
  };

  View.prototype.setTime = function (t) {
    this.t = Math.max(0, Math.min(this.m.tEnd, Number(t)));
    this.follow = false; // live: a chosen instant, no longer the one being simulated
    this.dirty = true;
  };
  View.prototype.play = function (local) {
    if (this.t >= this.m.tEnd && !this.live) this.t = 0;
    this.playing = true;
    this.lastNow = null;
    $("play").innerHTML = "&#10074;&#10074; pause";
    if (this.live && !local) this.live.control({ pause: false });
  };
  View.prototype.pause = function (local) {
    this.playing = false;
    $("play").innerHTML = "&#9654; play";
    this.dirty = true;
    if (this.live && !local) this.live.control({ pause: true });
  };
  View.prototype.setSpeed = function (speed, local) {
    speed = Number(speed);
    var select = $("speed");
    if (!Array.prototype.some.call(select.options, function (o) { return Number(o.value) === speed; })) {
      var option = document.createElement("option");
      option.value = String(speed);
      option.textContent = speed + "\u00d7";
      select.appendChild(option);
    }
    select.value = String(speed);
    this.speed = speed;
    if (this.live && !local) this.live.control({ speed: speed });
  };
  View.prototype.toggle = function () { if (this.playing) this.pause(); else this.play(); };
  View.prototype.step = function (sign) {
    this.pause();
    this.setTime(this.t + sign * this.stepSize);
  };

  View.prototype.tick = function (now) {
    this.stats.frames++;
    if (this.playing) {
      if (this.lastNow !== null) {
        this.t = Math.min(this.m.tEnd, this.t + (now - this.lastNow) / 1000 * this.speed);
        if (this.t >= this.m.tEnd && !this.live) this.pause(); // live: waits for the data
        // live, following: at most 0.6 s of the wall clock behind what was simulated
        if (this.live && this.follow) this.t = Math.max(this.t, this.m.tEnd - 0.6 * this.speed);
      }
      this.lastNow = now;
      this.dirty = true;
      this.fpsCount = (this.fpsCount || 0) + 1;
      if (!this.fpsSince) this.fpsSince = now;
      if (now - this.fpsSince >= 1000) {
        setText("fps", Math.round(this.fpsCount * 1000 / (now - this.fpsSince)) + " fps");
        this.fpsCount = 0;
        this.fpsSince = now;
      }
    } else {
      this.fpsSince = 0;
      this.fpsCount = 0;
    }
    if (this.dirty) {
      var started = performance.now();
      this.draw();
      this.stats.drawMs += performance.now() - started;
      this.stats.drawn++;
      this.dirty = false;
      if (this.stats.firstFrameMs === null) {
        this.stats.firstFrameMs = performance.now();
        $("message").textContent = "";
      }
    }
  };

  View.prototype.lineLife = function () { return Math.max(1.0, 0.5 * this.speed); };

  View.prototype.draw = function () {
    var m = this.m, meta = m.meta, t = this.t, tr = this.transform, ctx = this.ctx;
    var n = meta.n_robots, v = meta.v, s = tr.scale, W = tr.width, H = tr.height, r;
    var hw = W / 2, hh = H / 2;
    ctx.setTransform(tr.dpr, 0, 0, tr.dpr, 0, 0);
    ctx.fillStyle = "#fff";
    ctx.fillRect(0, 0, W, H);
    // areas: the nest, and the sources there at t (appearing, moving, vanishing)
    var R = meta.area_radius, K = m.K, here = m.sourcesAt(t), row = m.snapAt(t);
    var areas = [[0, 0, R, true, "nest"]], stock = [];
    for (var q0 = 0; q0 < K; q0++) {
      var src = here[q0];
      areas.push([src[0], src[1], src[2], src[3], STATE_NAMES[q0 + 1]]);
      stock.push(row >= 0 && m.capacity < Infinity ? m.snap.c["s_" + (q0 + 1)][row] : null);
    }
    ctx.font = "12px system-ui, sans-serif";
    ctx.textAlign = "center";
    for (var a = 0; a <= K; a++) {
      if (!areas[a][3]) continue;
      var cx = hw + (areas[a][0] - tr.cx) * s, cy = hh - (areas[a][1] - tr.cy) * s;
      var ar = areas[a][2] * s;
      ctx.beginPath();
      ctx.arc(cx, cy, ar, 0, 2 * Math.PI);
      ctx.fillStyle = AREA_FILL[a];
      ctx.fill();
      ctx.strokeStyle = AREA_EDGE[a];
      ctx.lineWidth = 1;
      ctx.stroke();
      var name = areas[a][4], level = a > 0 ? stock[a - 1] : null;
      if (level !== null && !isNaN(level)) { // the stock: an arc along the edge, and its units
        ctx.beginPath();
        ctx.arc(cx, cy, ar + 3, -Math.PI / 2, -Math.PI / 2 + 2 * Math.PI * level / m.capacity);
        ctx.lineWidth = 3;
        ctx.stroke();
        name += " \u00b7 " + Math.floor(level);
      }
      ctx.fillStyle = "#444";
      ctx.fillText(name, cx, cy + ar + 14);
    }
    // positions of the moment
    var pose = this.pose, outside = 0, failT = m.failT, nFailed = 0;
    var counts = this.stateCounts || (this.stateCounts = new Array(K + 1));
    counts.fill(0);
    for (r = 0; r < n; r++) {
      m.tracks[r].pose(t, v, pose);
      this.wx[r] = pose.x; this.wy[r] = pose.y; this.wh[r] = pose.h; this.st[r] = pose.state;
      this.px[r] = hw + (pose.x - tr.cx) * s;
      this.py[r] = hh - (pose.y - tr.cy) * s;
      this.failed[r] = failT[r] <= t ? 1 : 0;
      if (this.failed[r]) nFailed++;
      else if (!isNaN(pose.x)) counts[pose.state]++;
      if (this.px[r] < 0 || this.px[r] > W || this.py[r] < 0 || this.py[r] > H) outside++;
    }
    if (this.replay) this.replay.seek(t);
    var px = this.px, py = this.py;
    // categories of the moment (discs), the selected robot's on top
    if (this.replay instanceof CategoryReplay && this.show.categories) {
      var self = this;
      ctx.lineWidth = 1;
      this.replay.cats.forEach(function (cat) {
        if (cat.robot === self.selected) return;
        ctx.beginPath();
        ctx.arc(hw + (cat.x - tr.cx) * s, hh - (cat.y - tr.cy) * s, cat.r * s, 0, 2 * Math.PI);
        ctx.strokeStyle = cat.src >= 1 ? rgba(STATE_COLOURS[cat.src], 0.18) : "rgba(60,60,60,0.18)";
        ctx.stroke();
      });
      if (this.selected >= 0) {
        ctx.lineWidth = 2;
        this.replay.byRobot[this.selected].forEach(function (id) {
          var cat = self.replay.cats.get(id);
          ctx.beginPath();
          ctx.arc(hw + (cat.x - tr.cx) * s, hh - (cat.y - tr.cy) * s, cat.r * s, 0, 2 * Math.PI);
          ctx.strokeStyle = STATE_COLOURS[cat.src] || STATE_COLOURS[0];
          ctx.stroke();
        });
      }
    }
    // communication range
    if (this.show.range) {
      ctx.strokeStyle = "rgba(80,80,160,0.35)";
      ctx.lineWidth = 0.8;
      ctx.beginPath();
      for (r = 0; r < n; r++) {
        ctx.moveTo(px[r] + meta.d_comm * s, py[r]);
        ctx.arc(px[r], py[r], meta.d_comm * s, 0, 2 * Math.PI);
      }
      ctx.stroke();
    }
    // contact edges of the moment
    var nContacts = 0;
    if (this.show.contacts && m.hasContacts) {
      var ids = m.contacts.at(t), cc = m.con.c;
      ctx.strokeStyle = "rgba(60,60,60,0.45)";
      ctx.lineWidth = 1;
      ctx.beginPath();
      for (var q = 0; q < ids.length; q++) {
        var id = ids[q], ts = cc.ts[id];
        if (ts <= t && t < ts + cc.dur[id]) {
          ctx.moveTo(px[cc.i[id]], py[cc.i[id]]);
          ctx.lineTo(px[cc.j[id]], py[cc.j[id]]);
          nContacts++;
        }
      }
      ctx.stroke();
    }
    this.nContacts = nContacts;
    // games of the last moments: speaker -> hearer
    var nGames = 0;
    if (this.show.games && m.ev.n) {
      var ec = m.ev.c, life = this.lineLife(), hi = upper(ec.t, t, 0, m.ev.n);
      var lo = upper(ec.t, t - life, 0, hi);
      if (hi - lo > 400) lo = hi - 400;
      ctx.lineWidth = 1.5;
      for (var g = lo; g < hi; g++) {
        var sp = ec.a[g], op = ec.op[g];
        if (sp < 0 || op < 1) continue;
        var he = ec.b[g];
        ctx.globalAlpha = Math.max(0.1, 1 - (t - ec.t[g]) / life);
        ctx.strokeStyle = GAME_COLOURS[op] || "#333";
        ctx.beginPath();
        ctx.moveTo(px[sp], py[sp]);
        ctx.lineTo(px[he], py[he]);
        ctx.stroke();
        nGames++;
      }
      ctx.globalAlpha = 1;
    }
    // commitment changes of the last moments: a ring in the new colour
    if (m.com.n) {
      var kc = m.com.c, clife = this.lineLife() * 2, chi = upper(kc.t, t, 0, m.com.n);
      var clo = upper(kc.t, t - clife, 0, chi);
      ctx.lineWidth = 2;
      for (var e = clo; e < chi; e++) {
        var who = kc.robot[e], age = (t - kc.t[e]) / clife;
        ctx.globalAlpha = 1 - age;
        ctx.strokeStyle = STATE_COLOURS[kc.state[e]];
        ctx.beginPath();
        ctx.arc(px[who], py[who], 6 + 14 * age, 0, 2 * Math.PI);
        ctx.stroke();
      }
      ctx.globalAlpha = 1;
    }
    // robots
    var rad = Math.max(3.5, meta.body_radius * s);
    for (r = 0; r < n; r++) {
      if (isNaN(px[r])) continue;
      if (this.failed[r]) { // failed for good: hollow, crossed, no heading
        ctx.beginPath();
        ctx.arc(px[r], py[r], rad, 0, 2 * Math.PI);
        ctx.fillStyle = "#fff";
        ctx.fill();
        ctx.strokeStyle = r === this.selected ? "#000" : FAILED_INK;
        ctx.lineWidth = r === this.selected ? 2 : 1.2;
        ctx.stroke();
        var c7 = 0.7 * rad;
        ctx.beginPath();
        ctx.moveTo(px[r] - c7, py[r] - c7); ctx.lineTo(px[r] + c7, py[r] + c7);
        ctx.moveTo(px[r] - c7, py[r] + c7); ctx.lineTo(px[r] + c7, py[r] - c7);
        ctx.strokeStyle = FAILED_INK;
        ctx.lineWidth = 1.2;
        ctx.stroke();
        continue;
      }
      ctx.beginPath();
      ctx.arc(px[r], py[r], rad, 0, 2 * Math.PI);
      ctx.fillStyle = STATE_COLOURS[this.st[r]];
      ctx.fill();
      ctx.strokeStyle = r === this.selected ? "#000" : "rgba(0,0,0,0.55)";
      ctx.lineWidth = r === this.selected ? 2 : 0.7;
      ctx.stroke();
      var ch = Math.cos(this.wh[r]), sh = Math.sin(this.wh[r]);
      ctx.beginPath();
      ctx.moveTo(px[r] + 0.6 * rad * ch, py[r] - 0.6 * rad * sh);
      ctx.lineTo(px[r] + 1.6 * rad * ch, py[r] - 1.6 * rad * sh);
      ctx.strokeStyle = "rgba(0,0,0,0.7)";
      ctx.lineWidth = 1;
      ctx.stroke();
    }
    // labels
    var labels = this.last.label, inks = this.last.ink;
    labels.length = n;
    inks.length = n;
    ctx.font = "10px system-ui, sans-serif";
    ctx.textAlign = "left";
    for (r = 0; r < n; r++) {
      var lab = this.replay ? this.replay.label(r) : null;
      labels[r] = lab ? lab.text : "";
      inks[r] = "";
      if (!lab || !this.show.labels || isNaN(px[r])) continue;
      var word = lab.word !== null ? m.words[lab.word] : null;
      ctx.fillStyle = inks[r] = word ? WORD_INK[word.source] || "#333" : "#333";
      ctx.fillText(lab.text, px[r] + rad + 2, py[r] - rad - 1);
    }
    this.drawChart();
    // counters and the record of this frame
    setText("n-u", counts[0]);
    var bySource = [], stockNow = [], present = [];
    for (var k = 1; k <= K; k++) {
      setText("n-src-" + k, counts[k]);
      bySource.push(counts[k]);
      present.push(areas[k][3]);
      var el = $("src-" + k);
      if (el && this.shownAbsent[k] !== !areas[k][3]) { // a source gone: its counter greyed
        this.shownAbsent[k] = !areas[k][3];
        el.style.opacity = areas[k][3] ? "" : "0.45";
      }
      if (m.capacity < Infinity) {
        var lv = stock[k - 1];
        stockNow.push(lv === null || isNaN(lv) ? null : lv);
        setText("stock-" + k, lv === null || isNaN(lv) ? "-" : Math.floor(lv));
      }
    }
    if (m.failures) setText("n-failed", nFailed);
    setText("n-words", this.replay ? this.replay.present : "-");
    if (this.replay instanceof CategoryReplay) setText("n-cats", this.replay.count);
    setText("n-out", outside);
    setText("clock", "t = " + t.toFixed(1) + " s");
    var notch = Math.round(t / Math.max(m.tEnd, 1e-9) * 4000); // the thumb moves visibly
    if (notch !== this.sliderNotch || this.sliderNotch === undefined) {
      this.sliderNotch = notch;
      $("slider").value = String(t);
    }
    this.counts = { t: t, n_u: counts[0], n_a: counts[1], n_b: K >= 2 ? counts[2] : 0, n_by_source: bySource,
      present: present, stock: m.capacity < Infinity ? stockNow : null,
      n_failed: m.failures ? nFailed : null,
      n_words: this.replay ? this.replay.present : null,
      n_categories: this.replay instanceof CategoryReplay ? this.replay.count : null,
      contacts: nContacts, games: nGames, outside: outside };
    this.frame++;
    this.last.t = t;
    this.last.frame = this.frame;
    this.details();
  };

  View.prototype.details = function () {
    var r = this.selected;
    if (r < 0) { setText("details", ""); return; }
    var text = "robot " + r + ": " + (this.failed[r] ? "failed at " + fmt(this.m.failT[r], 1) + " s"
      : STATE_NAMES[this.st[r]]) + " at (" + this.wx[r].toFixed(3) + ", " + this.wy[r].toFixed(3) + ") m";
    if (this.replay instanceof NamingReplay) {
      text += ", words {" + Array.from(this.replay.inv[r]).sort(function (a, b) { return a - b; })
        .join(", ") + "}";
    } else if (this.replay instanceof CategoryReplay) {
      var rep = this.replay;
      text += ", categories: " + Array.from(rep.byRobot[r]).map(function (id) {
        var c = rep.cats.get(id);
        return (STATE_NAMES[c.src] || "?") + " (" + c.x.toFixed(2) + ", " + c.y.toFixed(2) + ") r " +
          c.r.toFixed(2) + " {" + Array.from(c.words).join(", ") + "}";
      }).join("; ");
    }
    setText("details", text);
  };

  /** Time series of the snapshots under the arena, with the current instant. */
  View.prototype.drawChart = function () {
    var m = this.m, dpr = this.transform.dpr, W = this.chart.width / dpr, H = this.chart.height / dpr;
    var ctx = this.cctx, sn = m.snap, c = sn.c, n = sn.n;
    var span = this.live ? Math.max(m.tEnd, m.meta.t_max || 0) : m.tEnd; // live: up to t_max
    var g = { left: 44, right: 44, top: 10, bottom: 22, t0: 0, t1: Math.max(span, 1e-9) };
    g.w = W - g.left - g.right;
    g.h = H - g.top - g.bottom;
    this.chartGeometry = g;
    if (!this.chartCache) {
      var off = document.createElement("canvas");
      off.width = this.chart.width;
      off.height = this.chart.height;
      var o = off.getContext("2d");
      o.setTransform(dpr, 0, 0, dpr, 0, 0);
      o.fillStyle = "#fff";
      o.fillRect(0, 0, W, H);
      o.strokeStyle = "#bbb";
      o.lineWidth = 1;
      o.strokeRect(g.left, g.top, g.w, g.h);
      var N = m.meta.n_robots, maxWords = 1, i;
      for (i = 0; i < n; i++) if (c.n_words[i] > maxWords) maxWords = c.n_words[i];
      var X = function (t) { return g.left + (t - g.t0) / (g.t1 - g.t0) * g.w; };
      var series = [[c.n_u, STATE_COLOURS[0], N, 1.5, []]];
      for (var src = 1; src <= m.K; src++) { // committed robots per source
        var col = new Float64Array(n);
        for (i = 0; i < n; i++) col[i] = m.snapCount(i, src);
        series.push([col, STATE_COLOURS[src], N, 1.5, []]);
      }
      series.push([c.n_words, "#222", maxWords, 1, [4, 3]]);
      if (m.failures) series.push([c.n_failed, FAILED_INK, N, 1, [1, 2]]);
      series.forEach(function (spec) {
        var col = spec[0], started = false;
        o.strokeStyle = spec[1];
        o.lineWidth = spec[3];
        o.setLineDash(spec[4]);
        o.beginPath();
        for (var k = 0; k < n; k++) {
          if (isNaN(col[k])) { started = false; continue; }
          var x = X(c.t[k]), y = g.top + g.h * (1 - col[k] / spec[2]);
          if (started) o.lineTo(x, y); else { o.moveTo(x, y); started = true; }
        }
        o.stroke();
      });
      o.setLineDash([]);
      o.fillStyle = "#555";
      o.font = "10px system-ui, sans-serif";
      o.textAlign = "right";
      o.fillText(String(N), g.left - 4, g.top + 8);
      o.fillText("0", g.left - 4, g.top + g.h);
      o.fillText("robots", g.left - 4, g.top + g.h / 2);
      o.textAlign = "left";
      if (m.meta.game !== "none") {
        o.fillText(String(maxWords), g.left + g.w + 4, g.top + 8);
        o.fillText("words", g.left + g.w + 4, g.top + g.h / 2);
        o.fillText("0", g.left + g.w + 4, g.top + g.h);
      }
      o.textAlign = "center";
      for (var tick = 0; tick <= 4; tick++) {
        var tt = g.t0 + tick / 4 * (g.t1 - g.t0);
        o.fillText(Math.round(tt) + " s", X(tt), H - 6);
      }
      this.chartCache = off;
    }
    var xc = Math.round(2 * (g.left + (this.t - g.t0) / (g.t1 - g.t0) * g.w)) / 2;
    if (xc === this.chartCursor && this.chartDrawn === this.chartCache) return;
    this.chartCursor = xc;
    this.chartDrawn = this.chartCache;
    ctx.setTransform(1, 0, 0, 1, 0, 0);
    ctx.drawImage(this.chartCache, 0, 0);
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    ctx.strokeStyle = "#000";
    ctx.lineWidth = 1;
    ctx.beginPath();
    ctx.moveTo(xc, g.top);
    ctx.lineTo(xc, g.top + g.h);
    ctx.stroke();
  };

  // ------------------------------------------------------------------ live mode
  /** A run being simulated (abm run --live): chunks fetched as they come, the page's
   * pause and speed sent to the simulation, so that what is shown is what runs now. */
  function Live(view, spec) {
    this.view = view;
    this.spec = spec;
    this.next = 0;
    this.status = spec.status;
    this.done = false;
    this.polls = 0;
  }
  Live.prototype.start = function () {
    var v = this.view;
    $("live-status").style.display = "";
    $("to-live").style.display = "";
    v.setSpeed(this.status.speed, true);
    v.follow = true;
    if (!this.status.paused) v.play(true);
    this.show();
    this.poll();
  };
  Live.prototype.show = function () {
    var st = this.status, text;
    if (st.error) text = "live: the run failed: " + st.error;
    else if (this.lost) text = "live: " + this.lost;
    else if (this.done) text = "live: the run ended at " + fmt(this.view.m.tEnd, 1) + " s";
    else if (st.paused) text = "live: paused at " + fmt(st.t, 1) + " s";
    else text = "live: simulating, " + fmt(st.t, 1) + " s";
    setText("live-status", text);
  };
  Live.prototype.poll = function () {
    var self = this, m = this.view.m;
    fetch(this.spec.chunks_url + "?from=" + this.next + "&wait=5", { cache: "no-store" })
      .then(function (r) {
        if (!r.ok) throw new Error("the server answered " + r.status);
        return r.json();
      })
      .then(function (answer) {
        var chain = Promise.resolve();
        answer.chunks.forEach(function (c) {
          chain = chain.then(function () { return m.append(c); }).then(function () { self.next++; });
        });
        return chain.then(function () {
          self.polls++;
          self.status = answer.status;
          if (answer.status.done && self.next >= answer.status.chunks) self.finish();
          self.show();
          if (!self.done) setTimeout(function () { self.poll(); }, 20);
        });
      })
      .catch(function (err) {
        self.lost = "the server stopped (" + (err && err.message ? err.message : err) +
          "): what came can be replayed";
        self.finish();
        self.show();
      });
  };
  Live.prototype.finish = function () {
    this.done = true;
    this.view.live = null; // a recorded run from now on
    this.view.chartCache = null;
    this.view.dirty = true;
    $("to-live").style.display = "none";
  };
  Live.prototype.control = function (what) {
    var self = this;
    return fetch(this.spec.control_url, { method: "POST", cache: "no-store",
      headers: { "Content-Type": "application/json" }, body: JSON.stringify(what) })
      .then(function (r) { return r.json(); })
      .then(function (status) { if (status && status.run_id) { self.status = status; self.show(); } })
      .catch(function () { /* the poll reports a lost server */ });
  };

  // ------------------------------------------------------------------ the API
  function frameRecord(view) {
    var n = view.m.meta.n_robots, out = { t: view.last.t, frame: view.last.frame, robots: [] };
    for (var r = 0; r < n; r++) {
      out.robots.push({ robot: r, x: view.wx[r], y: view.wy[r], heading: view.wh[r],
        px: view.px[r], py: view.py[r], state: STATE_NAMES[view.st[r]], failed: !!view.failed[r],
        label: view.last.label[r] || "", ink: view.last.ink[r] || "" });
    }
    return out;
  }

  var model = new Model(), view = null;
  var api = {
    ready: false,
    error: null,
    model: model,
    /** Add a chunk (the format of the embedded data; live mode fetches them). */
    append: function (chunk) { return model.append(chunk); },
    setTime: function (t) { view.setTime(t); view.tick(performance.now()); return view.t; },
    play: function () { view.play(); },
    pause: function () { view.pause(); },
    step: function (sign) { view.step(sign === undefined ? 1 : sign); view.tick(performance.now()); },
    setSpeed: function (speed) { view.setSpeed(speed); },
    toPixel: function (x, y) { return view.toPixel(x, y); },
    /** Where robot r is at time t, computed exactly as the frame loop does. */
    poseAt: function (r, t) { return model.tracks[r].pose(t, model.meta.v, {}); },
    get time() { return view ? view.t : null; },
    get playing() { return view ? view.playing : false; },
    get transform() { return view ? Object.assign({}, view.transform) : null; },
    get lastFrame() { return view ? frameRecord(view) : null; },
    get counts() { return view ? view.counts : null; },
    get stats() { return view ? Object.assign({}, view.stats) : null; },
    /** Live mode: chunks received, the simulation's last status (null: a recorded run). */
    get live() {
      var l = view && (view.live || view.wasLive);
      return l ? { received: l.next, done: l.done, status: l.status } : null;
    },
    get meta() { return model.meta; },
    get view() { return view; }
  };
  window.abmView = api;

  function fail(err) {
    api.error = String(err && err.message ? err.message : err);
    var el = $("message");
    el.textContent = "cannot show this run: " + api.error;
    el.className = "error";
  }

  try {
    var started = performance.now();
    var chunk = JSON.parse($("abm-data").textContent);
    model.append(chunk).then(function () {
      view = new View(model);
      view.stats.decodeMs = performance.now() - started;
      view.start();
      if (chunk.live) {
        view.live = view.wasLive = new Live(view, chunk.live);
        view.live.start();
      }
      api.ready = true;
    }).catch(fail);
  } catch (err) {
    fail(err);
  }
})();
