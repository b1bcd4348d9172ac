// sarbox replay page: draws one mission from the JSON in <script id="data"> on a canvas.
// No network, no libraries. Every error (bad data, a bug, a console.error) is written into
// #status ("error: ...") and into the visible #errors block, so a damaged page never stays
// blank and a headless browser can read the outcome from the DOM.
(function () {
  'use strict';
  var statusEl = document.getElementById('status');
  var errorsEl = document.getElementById('errors');
  var errors = [];
  var playing = false;

  function fail(msg) {
    playing = false;
    errors.push(String(msg));
    statusEl.textContent = 'error: ' + errors[0];
    statusEl.className = 'error';
    errorsEl.hidden = false;
    errorsEl.textContent = 'The replay could not be shown:\n' + errors.join('\n');
  }
  window.onerror = function (msg, src, line, col, err) {
    fail((err && err.message ? err.message : msg) + (line ? ' (replay script line ' + line + ')' : ''));
    return true;
  };
  window.addEventListener('unhandledrejection', function (e) { fail(e.reason); });
  var consoleError = console.error;
  console.error = function () {
    fail(Array.prototype.map.call(arguments, String).join(' '));
    consoleError.apply(console, arguments);
  };

  function need(ok, what) {
    if (!ok) throw new Error('replay data: ' + what);
  }
  function isArr(a, len) {
    return Array.isArray(a) && (len === undefined || a.length === len);
  }

  // ---- data ------------------------------------------------------------------------------
  function load() {
    var el = document.getElementById('data');
    need(el, 'the <script id="data"> block is missing');
    var d;
    try {
      d = JSON.parse(el.textContent);
    } catch (e) {
      throw new Error('replay data is not valid JSON: ' + e.message);
    }
    need(d && typeof d === 'object', 'not an object');
    need(d.v === 1, 'unknown data version ' + d.v + ' (this page reads version 1)');
    need(d.map && d.map.size > 0 && d.map.n > 0, 'map size and grid');
    // One drone, or a team (`drones`: one entry per drone): the page draws a fleet of either.
    d.multi = d.drones !== undefined;
    if (d.multi) {
      need(isArr(d.drones) && d.drones.length > 0, 'drones is not a list of drones');
      d.fleet = d.drones;
    } else {
      d.fleet = [{ k: 1, traj: d.traj, fov: d.fov, epochs: d.epochs }];
    }
    d.fleet.forEach(function (D, n) {
      var who = d.multi ? 'drone ' + (n + 1) + ': ' : '';
      need(D && typeof D === 'object', who + 'not an object');
      var T = D.traj;
      need(T && isArr(T.t) && T.t.length > 0, who + 'no trajectory');
      ['x', 'y', 'z', 'yaw'].forEach(function (k) { need(isArr(T[k], T.t.length), who + 'trajectory.' + k + ' has another length than trajectory.t'); });
      need(isArr(D.fov, T.t.length), who + 'one camera footprint per trajectory sample');
      need(isArr(D.epochs), who + 'epochs is not a list');
      D.epochs.forEach(function (e, k) { need(e && isArr(e.cells) && isArr(e.p, 3) && typeof e.t === 'number', who + 'epoch ' + k); });
      D.colour = d.multi ? PALETTE[n % PALETTE.length] : null;
    });
    // Every drone's epoch times, in order: what the epoch buttons step through.
    d.epochTimes = [];
    d.fleet.forEach(function (D) { D.epochs.forEach(function (e) { d.epochTimes.push(e.t); }); });
    d.epochTimes.sort(function (a, b) { return a - b; });
    ['buildings', 'trees', 'nofly', 'rois', 'detections', 'reports', 'truth', 'success', 'completeness'].forEach(function (k) {
      need(isArr(d[k]), k + ' is not a list');
    });
    var B = d.belief;
    need(B && isArr(B.t) && isArr(B.max, B.t.length) && isArr(B.q, B.t.length), 'belief frames');
    var cells = d.map.n * d.map.n;
    B.bytes = B.q.map(function (s, k) {
      var raw = atob(s);
      need(raw.length === cells, 'belief frame ' + k + ' has ' + raw.length + ' cells, the grid ' + cells);
      var a = new Uint8Array(cells);
      for (var i = 0; i < cells; i++) a[i] = raw.charCodeAt(i);
      return a;
    });
    d.buildings.forEach(function (b, k) { need(isArr(b, 6), 'building ' + k); });
    d.pbuildings = d.pbuildings || [];
    need(isArr(d.pbuildings), 'pbuildings is not a list');
    d.pbuildings.forEach(function (b, k) { need(b && isArr(b.rings) && b.rings.length > 0 && typeof b.h === 'number', 'polygon building ' + k); });
    d.truth.forEach(function (v, k) { need(v && isArr(v.p) && v.p.length > 0, 'vehicle ' + k); });
    return d;
  }

  // Index of the last element of the sorted list `a` (through `key`) <= t, or -1.
  function lastAtOrBefore(a, t, key) {
    var lo = 0, hi = a.length - 1, ans = -1;
    while (lo <= hi) {
      var mid = (lo + hi) >> 1;
      if (key(a[mid]) <= t + 1e-9) { ans = mid; lo = mid + 1; } else { hi = mid - 1; }
    }
    return ans;
  }
  function ident(x) { return x; }

  // One colour per drone of a team (a single drone keeps the page's own colours).
  var PALETTE = ['#1f77b4', '#ff7f0e', '#2ca02c', '#d62728', '#9467bd', '#8c564b', '#e377c2', '#17becf'];
  function rgba(hex, a) {
    var v = parseInt(hex.slice(1), 16);
    return 'rgba(' + ((v >> 16) & 255) + ',' + ((v >> 8) & 255) + ',' + (v & 255) + ',' + a + ')';
  }

  var d = null;
  var canvas = document.getElementById('map');
  var ctx = canvas.getContext('2d');
  var chart = document.getElementById('chart');
  var cctx = chart.getContext('2d');
  var slider = document.getElementById('time');
  var tip = document.getElementById('tip');
  var M = 10; // map margin, canvas pixels
  var S = 1; // canvas pixels per metre
  var now = 0;
  var lastMouse = null;

  // World metres -> canvas pixels: x east to the right, y north up.
  function px(x) { return M + x * S; }
  function py(y) { return M + (d.map.size - y) * S; }
  function wx(cx) { return (cx - M) / S; }
  function wy(cy) { return d.map.size - (cy - M) / S; }

  function layer(id) { return document.getElementById(id).checked; }

  function dronePose(D, t) {
    var T = D.traj;
    var k = lastAtOrBefore(T.t, t, ident);
    if (k < 0) k = 0;
    var k2 = Math.min(k + 1, T.t.length - 1);
    var f = k2 > k && T.t[k2] > T.t[k] ? Math.min(1, Math.max(0, (t - T.t[k]) / (T.t[k2] - T.t[k]))) : 0;
    var lerp = function (a) { return a[k] + (a[k2] - a[k]) * f; };
    return { k: k, x: lerp(T.x), y: lerp(T.y), z: lerp(T.z), yaw: T.yaw[f < 0.5 ? k : k2] };
  }

  function currentEpoch(D, t) { return lastAtOrBefore(D.epochs, t, function (e) { return e.t; }); }

  function vehicleAt(v, t) {
    var k = lastAtOrBefore(v.p, t, function (s) { return s[0]; });
    if (k < 0) k = 0;
    var a = v.p[k], b = v.p[Math.min(k + 1, v.p.length - 1)];
    if (b[0] <= a[0]) return [a[1], a[2]];
    var f = Math.min(1, Math.max(0, (t - a[0]) / (b[0] - a[0])));
    return [a[1] + (b[1] - a[1]) * f, a[2] + (b[2] - a[2]) * f];
  }

  function active(z, t) { return (z.from === null || z.from === undefined || t >= z.from) && (z.to === null || z.to === undefined || t <= z.to); }

  function rectCorners(b) {
    var c = Math.cos(b[4] * Math.PI / 180), s = Math.sin(b[4] * Math.PI / 180);
    return [[-1, -1], [1, -1], [1, 1], [-1, 1]].map(function (q) {
      var a = q[0] * b[2] / 2, e = q[1] * b[3] / 2;
      return [b[0] + a * c - e * s, b[1] + a * s + e * c];
    });
  }
  function poly(pts) {
    ctx.beginPath();
    pts.forEach(function (p, i) { if (i === 0) ctx.moveTo(px(p[0]), py(p[1])); else ctx.lineTo(px(p[0]), py(p[1])); });
    ctx.closePath();
  }
  // All rings of a polygon building in one path: filled even-odd, the holes stay open.
  function rings(rs) {
    ctx.beginPath();
    rs.forEach(function (pts) {
      pts.forEach(function (p, i) { if (i === 0) ctx.moveTo(px(p[0]), py(p[1])); else ctx.lineTo(px(p[0]), py(p[1])); });
      ctx.closePath();
    });
  }
  function inRings(p, rs) {
    return inPoly(p, rs[0]) && !rs.slice(1).some(function (h) { return inPoly(p, h); });
  }
  function inPoly(p, pts) {
    var inside = false;
    for (var i = 0, j = pts.length - 1; i < pts.length; j = i++) {
      var a = pts[i], b = pts[j];
      if ((a[1] > p[1]) !== (b[1] > p[1]) && p[0] < (b[0] - a[0]) * (p[1] - a[1]) / (b[1] - a[1]) + a[0]) inside = !inside;
    }
    return inside;
  }
  function hexagon(x, y, r) {
    ctx.beginPath();
    for (var k = 0; k < 6; k++) {
      var a = Math.PI / 3 * k;
      var X = px(x) + r * Math.cos(a), Y = py(y) + r * Math.sin(a);
      if (k === 0) ctx.moveTo(X, Y); else ctx.lineTo(X, Y);
    }
    ctx.closePath();
  }
  function colourOf(name) {
    return { Red: '#d62728', Blue: '#1f5fd6', White: '#ffffff', Black: '#111111', Silver: '#b0b0b0', Green: '#2ca02c', Yellow: '#f2d21b' }[name] || '#888';
  }
  function cellCentre(c) {
    var cs = d.map.size / d.map.n;
    return [(c[0] + 0.5) * cs, (c[1] + 0.5) * cs];
  }

  // ---- drawing ---------------------------------------------------------------------------
  function drawMap(t) {
    var size = d.map.size, n = d.map.n, cs = size / n;
    ctx.setTransform(1, 0, 0, 1, 0, 0);
    ctx.fillStyle = '#ffffff';
    ctx.fillRect(0, 0, canvas.width, canvas.height);
    ctx.fillStyle = '#fbfbf8';
    ctx.fillRect(px(0), py(size), size * S, size * S);

    // Belief heat map: the latest frame at or before t, scaled to its own maximum.
    var B = d.belief, bk = lastAtOrBefore(B.t, t, ident);
    if (layer('show-belief') && bk >= 0) {
      var q = B.bytes[bk];
      for (var k = 0; k < q.length; k++) {
        var v = q[k] / 255;
        if (v <= 0) continue;
        var i = k % n, j = Math.floor(k / n);
        ctx.fillStyle = 'rgba(' + Math.round(40 + 170 * (1 - v)) + ',' + Math.round(70 + 150 * (1 - v)) + ',' + Math.round(190 + 50 * (1 - v)) + ',' + (0.06 + 0.46 * v).toFixed(3) + ')';
        ctx.fillRect(px(i * cs), py((j + 1) * cs), cs * S + 0.5, cs * S + 0.5);
      }
    }
    // Grid lines, light.
    ctx.strokeStyle = 'rgba(0,0,0,0.06)';
    ctx.lineWidth = 1;
    ctx.beginPath();
    for (var g = 0; g <= n; g++) {
      ctx.moveTo(px(g * cs), py(0)); ctx.lineTo(px(g * cs), py(size));
      ctx.moveTo(px(0), py(g * cs)); ctx.lineTo(px(size), py(g * cs));
    }
    ctx.stroke();

    d.rois.forEach(function (r) {
      poly(r.pts);
      ctx.strokeStyle = '#2e8b3a'; ctx.lineWidth = 2; ctx.setLineDash([6, 3]); ctx.stroke(); ctx.setLineDash([]);
    });
    d.nofly.forEach(function (z) {
      var on = active(z, t);
      if (z.kind === 'cylinder') { ctx.beginPath(); ctx.arc(px(z.pts[0][0]), py(z.pts[0][1]), z.pts[1] * S, 0, 2 * Math.PI); } else { poly(z.pts); }
      ctx.fillStyle = on ? 'rgba(220,30,30,0.28)' : 'rgba(220,30,30,0.04)';
      ctx.fill();
      ctx.strokeStyle = on ? '#c01818' : 'rgba(192,24,24,0.45)';
      ctx.lineWidth = on ? 2 : 1;
      if (!on) ctx.setLineDash([4, 4]);
      ctx.stroke();
      ctx.setLineDash([]);
    });
    d.trees.forEach(function (tr) {
      ctx.beginPath(); ctx.arc(px(tr[0]), py(tr[1]), Math.max(1.5, tr[2] * S), 0, 2 * Math.PI);
      ctx.fillStyle = 'rgba(46,139,58,0.55)'; ctx.fill();
    });
    d.buildings.forEach(function (b) {
      poly(rectCorners(b));
      var shade = Math.round(200 - Math.min(1, b[5] / 40) * 110);
      ctx.fillStyle = 'rgb(' + shade + ',' + shade + ',' + shade + ')'; ctx.fill();
      ctx.strokeStyle = '#555'; ctx.lineWidth = 1; ctx.stroke();
    });
    d.pbuildings.forEach(function (b) {
      rings(b.rings);
      var shade = Math.round(200 - Math.min(1, b.h / 40) * 110);
      ctx.fillStyle = 'rgba(' + shade + ',' + shade + ',' + shade + ',' + (b.min > 0 ? 0.55 : 1) + ')'; ctx.fill('evenodd');
      ctx.strokeStyle = '#555'; ctx.lineWidth = 1;
      if (b.min > 0) ctx.setLineDash([4, 3]);
      ctx.stroke();
      ctx.setLineDash([]);
    });

    var poses = d.fleet.map(function (D) { return dronePose(D, t); });
    var eks = d.fleet.map(function (D) { return currentEpoch(D, t); });
    d.fleet.forEach(function (D, n) { drawTrack(D, poses[n]); });
    d.fleet.forEach(function (D, n) { if (layer('show-fov')) drawFov(D, poses[n]); });
    d.fleet.forEach(function (D, n) { if (layer('show-plan') && eks[n] >= 0) drawPlan(D, D.epochs[eks[n]]); });

    var truth = layer('show-truth');
    if (truth) {
      d.truth.forEach(function (v) {
        if (t + 1e-9 < v.from) return;
        var p = vehicleAt(v, t);
        hexagon(p[0], p[1], v.target ? 8 : 5);
        ctx.fillStyle = colourOf(v.colour); ctx.fill();
        ctx.strokeStyle = v.target ? '#000' : '#777'; ctx.lineWidth = v.target ? 2 : 1; ctx.stroke();
      });
    }
    if (layer('show-det')) {
      d.detections.forEach(function (q) {
        if (q[0] > t + 1e-9) return;
        var recent = t - q[0] < 3;
        var r = recent ? 5 : 3;
        ctx.strokeStyle = truth ? (q[5] === null ? '#d0008a' : '#0a7d8c') : '#333';
        ctx.lineWidth = recent ? 2 : 1;
        ctx.beginPath();
        ctx.moveTo(px(q[1]) - r, py(q[2]) - r); ctx.lineTo(px(q[1]) + r, py(q[2]) + r);
        ctx.moveTo(px(q[1]) - r, py(q[2]) + r); ctx.lineTo(px(q[1]) + r, py(q[2]) - r);
        ctx.stroke();
      });
    }
    // COP reports: the latest version of each track, numbered in the order tracks were first reported.
    var order = [], latest = {};
    d.reports.forEach(function (r) {
      if (r.t > t + 1e-9) return;
      if (!(r.track in latest)) order.push(r.track);
      latest[r.track] = r;
    });
    order.forEach(function (tr, i) {
      var r = latest[tr];
      ctx.beginPath(); ctx.arc(px(r.p[0]), py(r.p[1]), 9, 0, 2 * Math.PI);
      ctx.fillStyle = 'rgba(255,255,255,0.9)'; ctx.fill();
      ctx.strokeStyle = '#0b3d91'; ctx.lineWidth = 2.5; ctx.stroke();
      ctx.fillStyle = '#0b3d91'; ctx.font = 'bold 11px sans-serif'; ctx.textAlign = 'center'; ctx.textBaseline = 'middle';
      ctx.fillText(String(i + 1), px(r.p[0]), py(r.p[1]));
    });

    // Starts (a team: each drone's first position) and the drones: triangles along their headings.
    var starts = d.multi ? d.fleet.map(function (D) { return [D.traj.x[0], D.traj.y[0]]; }) : [d.start];
    starts.forEach(function (s0) {
      ctx.beginPath(); ctx.rect(px(s0[0]) - 4, py(s0[1]) - 4, 8, 8); ctx.strokeStyle = '#000'; ctx.lineWidth = 1.5; ctx.stroke();
    });
    d.fleet.forEach(function (D, n) { drawDrone(D, poses[n], n); });
    return { poses: poses, epochs: eks, pose: poses[0], epoch: eks[0], belief: bk, reported: order.length };
  }

  // The path ahead, faint, then the path flown so far.
  function drawTrack(D, pose) {
    var T = D.traj;
    ctx.lineWidth = 1; ctx.strokeStyle = D.colour ? rgba(D.colour, 0.25) : 'rgba(200,150,0,0.25)';
    ctx.beginPath();
    for (var a = 0; a < T.t.length; a++) { if (a === 0) ctx.moveTo(px(T.x[a]), py(T.y[a])); else ctx.lineTo(px(T.x[a]), py(T.y[a])); }
    ctx.stroke();
    ctx.lineWidth = 2.5; ctx.strokeStyle = D.colour || '#e0a800';
    ctx.beginPath();
    for (var b2 = 0; b2 <= pose.k; b2++) { if (b2 === 0) ctx.moveTo(px(T.x[b2]), py(T.y[b2])); else ctx.lineTo(px(T.x[b2]), py(T.y[b2])); }
    ctx.lineTo(px(pose.x), py(pose.y));
    ctx.stroke();
  }

  function drawFov(D, pose) {
    var f = D.fov[pose.k];
    if (f.length >= 6) {
      ctx.beginPath();
      for (var m = 0; m < f.length; m += 2) { if (m === 0) ctx.moveTo(px(f[m]), py(f[m + 1])); else ctx.lineTo(px(f[m]), py(f[m + 1])); }
      ctx.closePath();
      ctx.fillStyle = D.colour ? rgba(D.colour, 0.18) : 'rgba(255,200,0,0.22)'; ctx.fill();
      ctx.strokeStyle = D.colour ? rgba(D.colour, 0.8) : 'rgba(200,140,0,0.8)'; ctx.lineWidth = 1; ctx.stroke();
    }
  }

  // An epoch's plan: the chain of planned cells from where the planner was called.
  function drawPlan(D, e) {
    var c0 = D.colour || '#7b2cbf';
    ctx.strokeStyle = e.fb ? '#c01818' : c0;
    ctx.lineWidth = 2;
    if (e.fb || D.colour) ctx.setLineDash(e.fb ? [5, 4] : [2, 3]);
    ctx.beginPath();
    ctx.moveTo(px(e.p[0]), py(e.p[1]));
    e.cells.forEach(function (c) { var p = cellCentre(c); ctx.lineTo(px(p[0]), py(p[1])); });
    ctx.stroke();
    ctx.setLineDash([]);
    e.cells.forEach(function (c, i) {
      var p = cellCentre(c);
      ctx.beginPath(); ctx.arc(px(p[0]), py(p[1]), i === 0 ? 5 : 3.5, 0, 2 * Math.PI);
      ctx.fillStyle = i === 0 ? c0 : '#ffffff'; ctx.fill();
      ctx.strokeStyle = c0; ctx.lineWidth = 1.5; ctx.stroke();
    });
  }

  function drawDrone(D, pose, n) {
    var h = pose.yaw * Math.PI / 180, X = px(pose.x), Y = py(pose.y);
    ctx.beginPath();
    ctx.moveTo(X + 11 * Math.cos(h), Y - 11 * Math.sin(h));
    ctx.lineTo(X + 7 * Math.cos(h + 2.5), Y - 7 * Math.sin(h + 2.5));
    ctx.lineTo(X + 7 * Math.cos(h - 2.5), Y - 7 * Math.sin(h - 2.5));
    ctx.closePath();
    ctx.fillStyle = D.colour || '#e4002b'; ctx.fill(); ctx.strokeStyle = '#000'; ctx.lineWidth = 1.5; ctx.stroke();
    if (d.multi) {
      ctx.fillStyle = '#000'; ctx.font = 'bold 11px sans-serif'; ctx.textAlign = 'left'; ctx.textBaseline = 'middle';
      ctx.fillText(String(n + 1), X + 9, Y + 9);
    }
  }

  function seriesAt(list, t) { var k = lastAtOrBefore(list, t, function (s) { return s[0]; }); return k < 0 ? null : list[k][1]; }
  function completenessAt(t) {
    var k = Math.min(Math.floor(t + 1e-9), d.completeness.length - 1);
    return k < 0 ? null : d.completeness[k];
  }

  function drawChart(t) {
    var W = chart.width, H = chart.height, L = 34, R = 8, Tp = 18, Bt = 22;
    var lim = Math.max(d.limit, d.duration, 1);
    var cx = function (s) { return L + (W - L - R) * s / lim; };
    var cy = function (v) { return H - Bt - (H - Bt - Tp) * v; };
    cctx.setTransform(1, 0, 0, 1, 0, 0);
    cctx.fillStyle = '#fff'; cctx.fillRect(0, 0, W, H);
    cctx.strokeStyle = '#999'; cctx.lineWidth = 1;
    cctx.beginPath(); cctx.moveTo(L, Tp); cctx.lineTo(L, H - Bt); cctx.lineTo(W - R, H - Bt); cctx.stroke();
    cctx.fillStyle = '#444'; cctx.font = '10px sans-serif'; cctx.textAlign = 'right'; cctx.textBaseline = 'middle';
    [0, 0.5, 1].forEach(function (v) { cctx.fillText(v.toFixed(1), L - 4, cy(v)); });
    cctx.textAlign = 'center'; cctx.textBaseline = 'top';
    [0, 0.5, 1].forEach(function (f) { cctx.fillText(Math.round(lim * f) + ' s', cx(lim * f), H - Bt + 4); });
    cctx.lineWidth = 2;
    cctx.strokeStyle = '#1f5fd6';
    cctx.beginPath();
    d.success.forEach(function (s, i) { if (i === 0) cctx.moveTo(cx(s[0]), cy(s[1])); else cctx.lineTo(cx(s[0]), cy(s[1])); });
    cctx.stroke();
    cctx.strokeStyle = '#2ca02c';
    cctx.beginPath();
    var started = false;
    d.completeness.forEach(function (c, k) {
      if (c === null) { started = false; return; }
      if (!started) { cctx.moveTo(cx(k), cy(c)); started = true; } else { cctx.lineTo(cx(k), cy(c)); }
    });
    cctx.stroke();
    cctx.strokeStyle = '#e4002b'; cctx.lineWidth = 1;
    cctx.beginPath(); cctx.moveTo(cx(t), Tp); cctx.lineTo(cx(t), H - Bt); cctx.stroke();
    cctx.textAlign = 'left'; cctx.textBaseline = 'top'; cctx.font = '11px sans-serif';
    cctx.fillStyle = '#1f5fd6'; cctx.fillText('probability of success', L + 4, 2);
    cctx.fillStyle = '#2ca02c'; cctx.fillText('COP completeness', L + 150, 2);
  }

  function fmt(x, digits) { return x === null || x === undefined ? 'n/a' : Number(x).toFixed(digits); }

  function render() {
    var r = drawMap(now);
    drawChart(now);
    var D0 = d.fleet[0];
    var e = r.epoch >= 0 ? D0.epochs[r.epoch] : null;
    var dets = lastAtOrBefore(d.detections, now, function (q) { return q[0]; }) + 1;
    var B = d.belief;
    document.getElementById('clock').textContent = 't = ' + now.toFixed(1) + ' s of ' + d.duration.toFixed(1) + ' s (limit ' + d.limit + ' s)';
    var who = d.multi ? d.fleet.map(function (D, n) {
      var p = r.poses[n], k = r.epochs[n], en = k >= 0 ? D.epochs[k] : null;
      return 'drone ' + (n + 1) + '     x ' + p.x.toFixed(0) + ', y ' + p.y.toFixed(0) + ', z ' + p.z.toFixed(0) + ' m, epoch ' + (k + 1) + ' of ' + D.epochs.length +
        (en && en.fb ? ' (fallback)' : '') + '\n';
    }).join('') : 'epoch       ' + (r.epoch + 1) + ' of ' + D0.epochs.length + (e ? ' at t = ' + e.t.toFixed(1) + ' s: ' + e.cells.length + ' cell(s), ' + e.it + ' iterations' + (e.pwf ? ', planned while flying' : '') : '') + '\n' +
      (e && e.fb ? 'fallback    ' + e.fb + '\n' : '') +
      'drone       x ' + r.pose.x.toFixed(1) + ' m, y ' + r.pose.y.toFixed(1) + ' m, z ' + r.pose.z.toFixed(1) + ' m\n';
    document.getElementById('info').textContent = who +
      'detections  ' + dets + ' of ' + d.detections.length + '\n' +
      'COP         ' + r.reported + ' target(s) reported of ' + d.expected + ' expected\n' +
      'PoS         ' + fmt(seriesAt(d.success, now), 3) + '   completeness ' + fmt(completenessAt(now), 2) + '\n' +
      'belief      frame at t = ' + (r.belief >= 0 ? B.t[r.belief].toFixed(1) : '-') + ' s (' + B.t.length + ' frames' + (B.every ? ', every ' + B.every + ' s' : ', the report\'s snapshots') + '), max ' + (r.belief >= 0 ? B.max[r.belief].toPrecision(3) : '-') + '\n' +
      'end         ' + d.end + ' at ' + d.duration.toFixed(1) + ' s; completeness ' + fmt(d.cop.completeness, 2) + ', accuracy ' + fmt(d.cop.accuracy, 2) + ', latency ' + fmt(d.cop.latency, 1) + ' s' +
      (d.multi && d.team ? '\nseparation  ' + d.team.separation_m + ' m, ' + d.team.breaches.length + ' breach(es); ' + Math.round(100 * d.team.duplicated) + '% of ' + d.team.seen + ' cells seen by more than one drone' : '') +
      (d.violations ? '\nviolations  ' + d.violations : '');
    slider.value = String(now);
    document.getElementById('play').textContent = playing ? 'Pause' : 'Play';
    // For tests and scripts: where the drone is drawn, in page pixels.
    var rect = canvas.getBoundingClientRect();
    var sx = rect.width / canvas.width, sy = rect.height / canvas.height;
    statusEl.setAttribute('data-t', now.toFixed(2));
    statusEl.setAttribute('data-epoch', String(r.epoch));
    statusEl.setAttribute('data-drone-x', (rect.left + window.scrollX + px(r.pose.x) * sx).toFixed(1));
    statusEl.setAttribute('data-drone-y', (rect.top + window.scrollY + py(r.pose.y) * sy).toFixed(1));
    statusEl.setAttribute('data-drones', String(d.fleet.length));
    if (d.multi) {
      r.poses.forEach(function (p, n) {
        statusEl.setAttribute('data-drone-' + (n + 1) + '-x', (rect.left + window.scrollX + px(p.x) * sx).toFixed(1));
        statusEl.setAttribute('data-drone-' + (n + 1) + '-y', (rect.top + window.scrollY + py(p.y) * sy).toFixed(1));
      });
    }
    if (lastMouse) hover(lastMouse);
  }

  function hover(ev) {
    var rect = canvas.getBoundingClientRect();
    var cx = (ev.clientX - rect.left) * canvas.width / rect.width, cy = (ev.clientY - rect.top) * canvas.height / rect.height;
    var p = [wx(cx), wy(cy)], lines = [];
    d.buildings.forEach(function (b) { if (inPoly(p, rectCorners(b))) lines.push('building, ' + b[5] + ' m tall (' + b[2] + ' x ' + b[3] + ' m)'); });
    d.pbuildings.forEach(function (b) {
      if (inRings(p, b.rings)) lines.push('building, ' + b.h + ' m tall' + (b.min > 0 ? ', solid from ' + b.min + ' m (passable below)' : '') + (b.src ? ' (' + b.src + ')' : ''));
    });
    d.trees.forEach(function (tr) { if (Math.hypot(p[0] - tr[0], p[1] - tr[1]) <= Math.max(tr[2], 1)) lines.push('tree, top at ' + tr[3] + ' m'); });
    d.nofly.forEach(function (z) {
      var inside = z.kind === 'cylinder' ? Math.hypot(p[0] - z.pts[0][0], p[1] - z.pts[0][1]) <= z.pts[1] : inPoly(p, z.pts);
      if (!inside) return;
      var win = (z.from === null ? 'start' : z.from + ' s') + ' to ' + (z.to === null ? 'end' : z.to + ' s');
      lines.push('no-fly ' + z.name + ': ' + z.z[0] + '-' + z.z[1] + ' m, ' + win + (active(z, now) ? ' (active)' : ' (inactive now)'));
    });
    d.reports.forEach(function (r) { if (r.t <= now && Math.hypot(p[0] - r.p[0], p[1] - r.p[1]) * S <= 9) lines.push('COP report, track ' + r.track + ' at ' + r.t + ' s: ' + r.colour + ' ' + r.class + ', confidence ' + r.conf); });
    if (p[0] >= 0 && p[1] >= 0 && p[0] <= d.map.size && p[1] <= d.map.size) {
      var cs = d.map.size / d.map.n, i = Math.min(d.map.n - 1, Math.floor(p[0] / cs)), j = Math.min(d.map.n - 1, Math.floor(p[1] / cs));
      var bk = lastAtOrBefore(d.belief.t, now, ident);
      var bel = bk >= 0 ? (d.belief.bytes[bk][j * d.map.n + i] / 255 * d.belief.max[bk]).toPrecision(3) : '-';
      lines.push('cell (' + i + ', ' + j + '): belief ' + bel + ' | x ' + p[0].toFixed(0) + ' m, y ' + p[1].toFixed(0) + ' m');
    }
    if (!lines.length) { tip.hidden = true; return; }
    tip.hidden = false;
    tip.textContent = lines.join(' · ');
    tip.style.left = Math.min(cx + 12, 420) + 'px';
    tip.style.top = Math.max(0, cy - 26) + 'px';
  }

  function legend() {
    var own = d.multi ? d.fleet.map(function (D, n) {
      return [D.colour, 'drone ' + (n + 1) + ' (' + D.planner + '): path, camera footprint, plan (dotted)'];
    }) : [['#e0a800', 'path flown'], ['rgba(255,200,0,0.35)', 'camera footprint'], ['#7b2cbf', 'planned cells of the current epoch']];
    var items = [['#c8c8c8', 'building (darker = taller; hover for height)'], ['rgba(46,139,58,0.55)', 'tree'], ['rgba(220,30,30,0.28)', 'no-fly zone (dashed: outside its time window)']]
      .concat(own, [['rgba(60,90,200,0.7)', 'belief (' + (d.multi ? 'fused from every camera, ' : '') + 'scaled to the frame maximum)'],
        ['#ffffff', 'COP report (numbered)'], ['#d62728', 'ground truth vehicle (large: target of interest)']]);
    var el = document.getElementById('legend');
    items.forEach(function (it) {
      var sw = document.createElement('span'); sw.className = 'sw'; sw.style.background = it[0];
      el.appendChild(sw); el.appendChild(document.createTextNode(it[1]));
      el.appendChild(document.createElement('br'));
    });
    var looking = document.createElement('div');
    looking.textContent = 'looking for: ' + (d.interest.join(', ') || 'nothing') + '. Detections: x (with ground truth: teal = true, magenta = false positive).';
    el.appendChild(looking);
  }

  // ---- controls --------------------------------------------------------------------------
  var lastFrame = null;
  function tick(ts) {
    if (!playing) { lastFrame = null; return; }
    if (lastFrame !== null) {
      now = Math.min(d.duration, now + (ts - lastFrame) / 1000 * Number(document.getElementById('speed').value));
      if (now >= d.duration) playing = false;
    }
    lastFrame = ts;
    render();
    if (playing) requestAnimationFrame(tick);
  }
  function setPlaying(on) {
    playing = on && errors.length === 0;
    if (playing) {
      if (now >= d.duration) now = 0;
      lastFrame = null;
      requestAnimationFrame(tick);
    }
    render();
  }
  function jumpEpoch(dir) {
    var E = d.epochTimes;
    var k = lastAtOrBefore(E, now, ident);
    var target = dir > 0 ? E[k + 1] : (k >= 0 && now - E[k] > 0.05 ? E[k] : E[k - 1]);
    now = target !== undefined ? target : (dir > 0 ? d.duration : 0);
    playing = false;
    render();
  }
  function fromHash() {
    var m = /(?:^#|&)t=([0-9.]+)/.exec(location.hash);
    if (!m) return false;
    now = Math.min(d.duration, Math.max(0, parseFloat(m[1]) || 0));
    playing = false;
    var tr = /(?:^#|&)truth=([01])/.exec(location.hash);
    if (tr) document.getElementById('show-truth').checked = tr[1] === '1';
    return true;
  }

  function main() {
    d = load();
    S = (canvas.width - 2 * M) / d.map.size;
    slider.max = String(d.duration);
    legend();
    document.getElementById('play').onclick = function () { setPlaying(!playing); };
    document.getElementById('next').onclick = function () { jumpEpoch(1); };
    document.getElementById('prev').onclick = function () { jumpEpoch(-1); };
    slider.oninput = function () { now = parseFloat(slider.value) || 0; render(); };
    Array.prototype.forEach.call(document.querySelectorAll('#layers input'), function (el) { el.onchange = render; });
    canvas.onmousemove = function (ev) { lastMouse = ev; hover(ev); };
    canvas.onmouseleave = function () { lastMouse = null; tip.hidden = true; };
    document.addEventListener('keydown', function (ev) {
      if (ev.target && ev.target.tagName === 'SELECT') return;
      if (ev.key === ' ') { ev.preventDefault(); setPlaying(!playing); } else if (ev.key === 'ArrowRight') { jumpEpoch(1); } else if (ev.key === 'ArrowLeft') { jumpEpoch(-1); }
    });
    window.addEventListener('hashchange', function () { if (fromHash()) render(); });
    var fixed = fromHash();
    render();
    if (errors.length === 0) {
      statusEl.textContent = 'ok';
      statusEl.setAttribute('data-load-ms', performance.now().toFixed(0));
    }
    // Without a #t=... the replay plays from the start.
    if (!fixed) setPlaying(true);
  }

  try {
    main();
  } catch (e) {
    fail(e && e.message ? e.message : e);
  }
})();
