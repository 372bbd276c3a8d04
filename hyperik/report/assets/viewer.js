// The interactive 3-D view of a hyperik plan: a canvas-2D renderer with no dependencies and no network use.
// It reads the JSON block #viewer-data (metres, base frame or, where the base floats, the inertial frame with
// the base's axes drawn where it is; z up) and draws, in an orthographic projection
// sorted back to front, the scene's triangles, the tool path, the node targets with their directions and the
// arm (its links as thick lines U1..UM, T). Drag to rotate, shift-drag or right-drag to pan, the wheel to
// zoom; the slider, the play button and the node buttons choose the time, and so does the address
// (report.html#node=<label> or #t=<seconds>). After each drawing the canvas carries data-drawn (the number of
// primitives) and data-labels (the boxes of the node labels, "x0,y0,x1,y1;...", CSS pixels of the canvas);
// after the first, data-ink (the share of pixels not of the background), data-rect (its place in the page,
// CSS pixels) and data-state (what it shows). Errors are listed in #viewer-errors.
(function () {
  "use strict";
  var errors = document.getElementById("viewer-errors");
  function report(message) {
    if (!errors) { return; }
    errors.hidden = false;
    errors.textContent += message + "\n";
    errors.dataset.count = String(Number(errors.dataset.count || "0") + 1);
  }
  window.addEventListener("error", function (e) { report("error: " + e.message); });
  window.addEventListener("unhandledrejection", function (e) { report("error: " + e.reason); });

  var block = document.getElementById("viewer-data");
  var canvas = document.getElementById("viewer-canvas");
  if (!block || !canvas || !canvas.getContext) { return; }
  var data = JSON.parse(block.textContent);
  var ctx = canvas.getContext("2d");
  var slider = document.getElementById("viewer-time");
  var playButton = document.getElementById("viewer-play");
  var label = document.getElementById("viewer-label");
  var sceneBox = document.getElementById("viewer-scene");
  var BACKGROUND = "#fbfcfd";
  var AXES = ["#c53030", "#2f855a", "#2b6cb0"];  // the axes of a floating base
  var M = data.points_per_arm;
  var frames = data.frames;
  var nFrames = frames.t.length;
  var view = { az: -58 * Math.PI / 180, el: 22 * Math.PI / 180, zoom: 1, panX: 0, panY: 0 };
  var state = { frame: 0, node: -1, playing: false, lastTime: 0, simTime: 0 };

  // --- projection
  function basis() {
    var ca = Math.cos(view.az), sa = Math.sin(view.az), ce = Math.cos(view.el), se = Math.sin(view.el);
    var eye = [ce * ca, ce * sa, se];              // from the centre towards the viewer
    var right = [-sa, ca, 0];
    var up = [-se * ca, -se * sa, ce];             // eye x right
    return { eye: eye, right: right, up: up };
  }

  function projector(width, height) {
    var b = basis(), c = data.centre;
    var scale = view.zoom * Math.min(width, height) / (1.9 * data.half);
    return {
      scale: scale,
      eye: b.eye,
      at: function (x, y, z) {
        var dx = x - c[0], dy = y - c[1], dz = z - c[2];
        return [
          width / 2 + view.panX + scale * (dx * b.right[0] + dy * b.right[1] + dz * b.right[2]),
          height / 2 + view.panY - scale * (dx * b.up[0] + dy * b.up[1] + dz * b.up[2]),
          dx * b.eye[0] + dy * b.eye[1] + dz * b.eye[2]
        ];
      }
    };
  }

  // --- what is drawn
  function armPoints() {
    if (state.node >= 0 && data.nodes[state.node].points) { return data.nodes[state.node].points; }
    return frames.points[state.frame];
  }

  function clearanceColour(clearance) {
    if (clearance === null || clearance === undefined) { return "#2b6cb0"; }
    var margin = data.margin || 0;
    if (clearance <= 0 || clearance < margin) { return "#c53030"; }
    return clearance < 2 * margin ? "#dd6b20" : "#2b6cb0";
  }

  function currentClearance() {
    if (state.node >= 0) { return data.nodes[state.node].clearance; }
    return frames.clearance[state.frame];
  }

  function collect(p) {
    var items = [];
    var s = data.scene;
    if (s && (!sceneBox || sceneBox.checked)) {
      var v = s.vertices, f = s.faces, e = p.eye;
      for (var i = 0; i < f.length; i += 3) {
        var a = 3 * f[i], b = 3 * f[i + 1], c = 3 * f[i + 2];
        var ux = v[b] - v[a], uy = v[b + 1] - v[a + 1], uz = v[b + 2] - v[a + 2];
        var wx = v[c] - v[a], wy = v[c + 1] - v[a + 1], wz = v[c + 2] - v[a + 2];
        var nx = uy * wz - uz * wy, ny = uz * wx - ux * wz, nz = ux * wy - uy * wx;
        var norm = Math.sqrt(nx * nx + ny * ny + nz * nz) || 1;
        var facing = Math.abs(nx * e[0] + ny * e[1] + nz * e[2]) / norm;
        var pa = p.at(v[a], v[a + 1], v[a + 2]), pb = p.at(v[b], v[b + 1], v[b + 2]);
        var pc = p.at(v[c], v[c + 1], v[c + 2]);
        items.push({ kind: "tri", depth: (pa[2] + pb[2] + pc[2]) / 3, pts: [pa, pb, pc],
                     shade: 0.5 + 0.5 * facing });
      }
    }
    var path = data.path;
    for (var j = 0; j + 5 < path.length; j += 3) {
      var q0 = p.at(path[j], path[j + 1], path[j + 2]), q1 = p.at(path[j + 3], path[j + 4], path[j + 5]);
      items.push({ kind: "path", depth: (q0[2] + q1[2]) / 2, pts: [q0, q1],
                   colour: data.path_colour ? data.path_colour[j / 3 + 1] : null });
    }
    data.nodes.forEach(function (node, k) {
      var t = node.target, tp = p.at(t[0], t[1], t[2]);
      var d = node.direction, len = 0.18 * data.half;
      var tip = p.at(t[0] + len * d[0], t[1] + len * d[1], t[2] + len * d[2]);
      items.push({ kind: "target", depth: tp[2], pts: [tp, tip], node: node, chosen: k === state.node });
    });
    var arm = armPoints();
    if (arm) {
      var colour = clearanceColour(currentClearance());
      var width = Math.max(2, 2 * data.radius * p.scale);
      var at = [], linkDepth = [];
      for (var m = 0; m < M; m++) { at.push(p.at(arm[3 * m], arm[3 * m + 1], arm[3 * m + 2])); }
      for (m = 0; m + 1 < M; m++) {
        linkDepth.push((at[m][2] + at[m + 1][2]) / 2);
        items.push({ kind: "link", depth: linkDepth[m], pts: [at[m], at[m + 1]], colour: colour,
                     width: width });
      }
      for (m = 0; m < M; m++) {  // a joint shows on top of the links it joins
        var over = Math.max(m > 0 ? linkDepth[m - 1] : -Infinity, m + 1 < M ? linkDepth[m] : -Infinity);
        items.push({ kind: "joint", depth: over + 1e-9, pts: [at[m]], width: width, last: m === M - 1 });
      }
    }
    var axes = state.node >= 0 ? data.nodes[state.node].base : (frames.base ? frames.base[state.frame] : null);
    var base = axes ? p.at(axes[0], axes[1], axes[2]) : p.at(0, 0, 0);
    items.push({ kind: "base", depth: base[2], pts: [base] });
    for (var ax = 1; axes && ax < 4; ax++) {  // a floating base: its axes, x y z
      var end = p.at(axes[3 * ax], axes[3 * ax + 1], axes[3 * ax + 2]);
      items.push({ kind: "axis", depth: (base[2] + end[2]) / 2, pts: [base, end], colour: AXES[ax - 1] });
    }
    items.sort(function (x, y) { return x.depth - y.depth; });
    return items;
  }

  function drawItem(it) {
    var pts = it.pts;
    switch (it.kind) {
      case "tri": {
        var g = Math.round(125 + 90 * it.shade);
        ctx.fillStyle = "rgba(" + Math.round(g * 0.86) + "," + Math.round(g * 0.9) + "," + g + ",0.55)";
        ctx.beginPath();
        ctx.moveTo(pts[0][0], pts[0][1]); ctx.lineTo(pts[1][0], pts[1][1]); ctx.lineTo(pts[2][0], pts[2][1]);
        ctx.closePath();
        ctx.fill();
        break;
      }
      case "path":
        ctx.strokeStyle = it.colour || "rgba(80,80,80,0.75)"; ctx.lineWidth = it.colour ? 1.8 : 1.2;
        ctx.beginPath(); ctx.moveTo(pts[0][0], pts[0][1]); ctx.lineTo(pts[1][0], pts[1][1]); ctx.stroke();
        break;
      case "target": {
        ctx.strokeStyle = "#b7791f"; ctx.lineWidth = 2;
        ctx.beginPath(); ctx.moveTo(pts[0][0], pts[0][1]); ctx.lineTo(pts[1][0], pts[1][1]); ctx.stroke();
        var r = it.node.inserted ? 4 : 7;
        ctx.fillStyle = it.chosen ? "#e53e3e" : "#d69e2e"; ctx.strokeStyle = "#333"; ctx.lineWidth = 1;
        ctx.beginPath();
        ctx.moveTo(pts[0][0], pts[0][1] - r); ctx.lineTo(pts[0][0] + r, pts[0][1]);
        ctx.lineTo(pts[0][0], pts[0][1] + r); ctx.lineTo(pts[0][0] - r, pts[0][1]);
        ctx.closePath(); ctx.fill(); ctx.stroke();
        break;
      }
      case "link":
        ctx.strokeStyle = it.colour; ctx.lineWidth = it.width; ctx.lineCap = "round";
        ctx.beginPath(); ctx.moveTo(pts[0][0], pts[0][1]); ctx.lineTo(pts[1][0], pts[1][1]); ctx.stroke();
        ctx.lineCap = "butt";
        break;
      case "joint":
        ctx.fillStyle = it.last ? "#e53e3e" : "#1a365d";
        ctx.beginPath();
        var radius = it.last ? Math.max(4, 0.45 * it.width) : Math.max(1.5, 0.3 * it.width);
        ctx.arc(pts[0][0], pts[0][1], radius, 0, 2 * Math.PI);
        ctx.fill();
        break;
      case "base":
        ctx.fillStyle = "#333";
        ctx.fillRect(pts[0][0] - 6, pts[0][1] - 6, 12, 12);
        break;
      case "axis":
        ctx.strokeStyle = it.colour; ctx.lineWidth = 2.5;
        ctx.beginPath(); ctx.moveTo(pts[0][0], pts[0][1]); ctx.lineTo(pts[1][0], pts[1][1]); ctx.stroke();
        break;
    }
  }

  // Node labels, drawn over everything and placed so that none covers another, a target or leaves the canvas:
  // each in turn takes the first free place around its target (up right, right, down right, up, down, up left,
  // left, down left), one label height away, then two, ... six; where none is free, the place that overlaps
  // least. A label that stands off its target gets a leader line. (hyperik.report.view3d.place_labels places
  // the animation's labels the same way.)
  var LABEL_DIRECTIONS = [[1, -1], [1, 0], [1, 1], [0, -1], [0, 1], [-1, -1], [-1, 0], [-1, 1]];
  function shared(a, b) {
    var w = Math.min(a[2], b[2]) - Math.max(a[0], b[0]), h = Math.min(a[3], b[3]) - Math.max(a[1], b[1]);
    return Math.max(w, 0) * Math.max(h, 0);
  }
  function drawLabels(items, width, height) {
    var targets = items.filter(function (it) { return it.kind === "target"; });
    var marks = targets.map(function (it) {
      var q = it.pts[0]; return [q[0] - 7, q[1] - 7, q[0] + 7, q[1] + 7];
    });
    var placed = [], bounds = [0, 0, width, height];
    ctx.font = "12px sans-serif"; ctx.textBaseline = "middle";
    targets.forEach(function (it) {
      if (it.node.inserted) { return; }
      var q = it.pts[0], w = ctx.measureText(it.node.label).width + 4, h = 15, best = null, bestCost = Infinity;
      for (var ring = 1; ring <= 6 && bestCost > 0; ring++) {
        var gap = ring * h * 0.8;
        for (var d = 0; d < LABEL_DIRECTIONS.length && bestCost > 0; d++) {
          var dx = LABEL_DIRECTIONS[d][0], dy = LABEL_DIRECTIONS[d][1];
          var cx = q[0] + dx * (gap + w / 2), cy = q[1] + dy * (gap + h / 2);
          var box = [cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2];
          var cost = w * h - shared(box, bounds);
          placed.concat(marks).forEach(function (other) { cost += shared(box, other); });
          if (cost < bestCost) { best = { box: box, ring: ring }; bestCost = cost; }
        }
      }
      placed.push(best.box);
      if (best.ring > 1) {  // a leader from the target to the nearest point of its label
        var ex = Math.max(best.box[0], Math.min(q[0], best.box[2]));
        var ey = Math.max(best.box[1], Math.min(q[1], best.box[3]));
        ctx.strokeStyle = "rgba(80,80,80,0.8)"; ctx.lineWidth = 1;
        ctx.beginPath(); ctx.moveTo(q[0], q[1]); ctx.lineTo(ex, ey); ctx.stroke();
      }
      ctx.fillStyle = "rgba(251,252,253,0.85)";
      ctx.fillRect(best.box[0], best.box[1], best.box[2] - best.box[0], best.box[3] - best.box[1]);
      ctx.fillStyle = it.chosen ? "#c53030" : "#222";
      ctx.fillText(it.node.label, best.box[0] + 2, (best.box[1] + best.box[3]) / 2);
    });
    ctx.textBaseline = "alphabetic";
    return placed;
  }

  function drawTriad(p, width, height) {
    var b = basis(), o = [46, height - 46], names = ["x", "y", "z"];
    var colours = ["#c53030", "#2f855a", "#2b6cb0"];
    for (var i = 0; i < 3; i++) {
      var axis = [0, 0, 0]; axis[i] = 1;
      var sx = axis[0] * b.right[0] + axis[1] * b.right[1] + axis[2] * b.right[2];
      var sy = axis[0] * b.up[0] + axis[1] * b.up[1] + axis[2] * b.up[2];
      ctx.strokeStyle = colours[i]; ctx.fillStyle = colours[i]; ctx.lineWidth = 2;
      ctx.beginPath(); ctx.moveTo(o[0], o[1]); ctx.lineTo(o[0] + 30 * sx, o[1] - 30 * sy); ctx.stroke();
      ctx.font = "12px sans-serif"; ctx.fillText(names[i], o[0] + 36 * sx - 3, o[1] - 36 * sy + 4);
    }
    // a scale bar of a round length near a fifth of the view
    var target = 0.4 * data.half, step = Math.pow(10, Math.floor(Math.log10(target)));
    var bar = [1, 2, 5, 10].map(function (k) { return k * step; })
      .filter(function (v) { return v <= target; }).pop();
    var px = bar * p.scale;
    ctx.strokeStyle = "#333"; ctx.fillStyle = "#333"; ctx.lineWidth = 2;
    ctx.beginPath(); ctx.moveTo(width - 20 - px, height - 24); ctx.lineTo(width - 20, height - 24);
    ctx.stroke();
    ctx.font = "12px sans-serif";
    ctx.fillText(bar >= 1 ? bar + " m" : Math.round(bar * 1000) + " mm", width - 20 - px, height - 32);
  }

  function describe() {
    var c = currentClearance(), text;
    if (state.node >= 0) {
      var node = data.nodes[state.node];
      text = "node " + node.label + (node.inserted ? " (inserted)" : "") + ", t = " + node.t.toFixed(2) +
        " s";
      if (!node.points) { text += ", no solution"; }
    } else {
      var phase = frames.phase ? frames.phase[state.frame] : "mission";
      text = (phase !== "mission" ? phase + ", " : "") + "t = " + frames.t[state.frame].toFixed(2) + " of " +
        frames.t[nFrames - 1].toFixed(2) + " s";
    }
    if (data.has_environment) {
      text += ", clearance " + (c === null || c === undefined ? "n/a" : (1000 * c).toFixed(1) + " mm");
    }
    return text;
  }

  function draw() {
    var ratio = window.devicePixelRatio || 1;
    var width = canvas.clientWidth, height = canvas.clientHeight;
    if (canvas.width !== Math.round(width * ratio) || canvas.height !== Math.round(height * ratio)) {
      canvas.width = Math.round(width * ratio); canvas.height = Math.round(height * ratio);
    }
    ctx.setTransform(ratio, 0, 0, ratio, 0, 0);
    ctx.fillStyle = BACKGROUND;
    ctx.fillRect(0, 0, width, height);
    var p = projector(width, height);
    var items = collect(p);
    items.forEach(drawItem);
    var labelled = drawLabels(items, width, height);
    drawTriad(p, width, height);
    if (label) { label.textContent = describe(); }
    canvas.dataset.drawn = String(items.length);
    canvas.dataset.labels = labelled.map(function (b) { return b.map(Math.round).join(","); }).join(";");
  }

  function measureInk() {
    var w = canvas.width, h = canvas.height;
    if (!w || !h) { return; }
    var pixels = ctx.getImageData(0, 0, w, h).data, ink = 0;
    for (var i = 0; i < pixels.length; i += 4) {
      var off = Math.abs(pixels[i] - 0xfb) + Math.abs(pixels[i + 1] - 0xfc) + Math.abs(pixels[i + 2] - 0xfd);
      if (off > 24) { ink++; }
    }
    canvas.dataset.ink = (ink / (w * h)).toFixed(4);
    var rect = canvas.getBoundingClientRect();
    canvas.dataset.rect = [rect.left + window.scrollX, rect.top + window.scrollY, rect.width, rect.height]
      .map(Math.round).join(",");
  }

  // --- time
  function frameAt(t) {
    var lo = 0, hi = nFrames - 1;
    while (lo < hi) {
      var mid = (lo + hi + 1) >> 1;
      if (frames.t[mid] <= t) { lo = mid; } else { hi = mid - 1; }
    }
    return lo;
  }

  function showFrame(i) {
    state.frame = Math.max(0, Math.min(nFrames - 1, i));
    state.node = -1;
    if (slider) { slider.value = String(state.frame); }
    markNodeButtons();
    draw();
  }

  function tick(now) {
    if (!state.playing) { return; }
    var dt = state.lastTime ? (now - state.lastTime) / 1000 : 0;
    state.lastTime = now;
    state.simTime += dt * data.playback_speed;
    if (state.simTime > frames.t[nFrames - 1]) { state.simTime = frames.t[0]; }
    showFrame(frameAt(state.simTime));
    window.requestAnimationFrame(tick);
  }

  function setPlaying(on) {
    state.playing = on && nFrames > 1;
    if (playButton) { playButton.textContent = state.playing ? "Pause" : "Play"; }
    if (state.playing) {
      state.lastTime = 0;
      state.simTime = frames.t[state.frame] >= frames.t[nFrames - 1] ? frames.t[0] : frames.t[state.frame];
      window.requestAnimationFrame(tick);
    }
  }

  function markNodeButtons() {
    var buttons = document.querySelectorAll("#viewer-nodes button");
    for (var i = 0; i < buttons.length; i++) {
      buttons[i].classList.toggle("on", Number(buttons[i].dataset.node) === state.node);
    }
  }

  var nodeBox = document.getElementById("viewer-nodes");
  if (nodeBox) {
    data.nodes.forEach(function (node, k) {
      var button = document.createElement("button");
      button.type = "button";
      button.dataset.node = String(k);
      button.textContent = node.label + (node.inserted ? "*" : "");
      button.title = "the arm at node " + node.label + (node.inserted ? " (inserted)" : "") + ", t = " +
        node.t.toFixed(2) + " s";
      button.addEventListener("click", function () {
        setPlaying(false);
        if (nFrames) { state.frame = frameAt(node.t); if (slider) { slider.value = String(state.frame); } }
        state.node = k;
        markNodeButtons();
        draw();
      });
      nodeBox.appendChild(button);
    });
  }
  if (slider) {
    slider.max = String(Math.max(0, nFrames - 1));
    slider.disabled = nFrames < 2;
    slider.addEventListener("input", function () { setPlaying(false); showFrame(Number(slider.value)); });
  }
  if (playButton) {
    playButton.disabled = nFrames < 2;
    playButton.addEventListener("click", function () { setPlaying(!state.playing); });
  }
  if (sceneBox) { sceneBox.addEventListener("change", draw); }
  var resetButton = document.getElementById("viewer-reset");
  function resetView() {
    view.az = -58 * Math.PI / 180; view.el = 22 * Math.PI / 180; view.zoom = 1; view.panX = 0; view.panY = 0;
    draw();
  }
  if (resetButton) { resetButton.addEventListener("click", resetView); }

  // --- mouse and touch
  var drag = null;
  canvas.addEventListener("contextmenu", function (e) { e.preventDefault(); });
  canvas.addEventListener("pointerdown", function (e) {
    drag = { x: e.clientX, y: e.clientY, pan: e.shiftKey || e.button === 2 };
    canvas.setPointerCapture(e.pointerId);
  });
  canvas.addEventListener("pointermove", function (e) {
    if (!drag) { return; }
    var dx = e.clientX - drag.x, dy = e.clientY - drag.y;
    drag.x = e.clientX; drag.y = e.clientY;
    if (drag.pan) {
      view.panX += dx; view.panY += dy;
    } else {
      view.az -= 0.01 * dx;
      view.el = Math.max(-Math.PI / 2 + 0.01, Math.min(Math.PI / 2 - 0.01, view.el + 0.01 * dy));
    }
    draw();
  });
  function endDrag() { drag = null; }
  canvas.addEventListener("pointerup", endDrag);
  canvas.addEventListener("pointercancel", endDrag);
  canvas.addEventListener("dblclick", resetView);
  canvas.addEventListener("wheel", function (e) {
    e.preventDefault();
    view.zoom = Math.max(0.2, Math.min(40, view.zoom * Math.exp(-0.0015 * e.deltaY)));
    draw();
  }, { passive: false });
  window.addEventListener("resize", draw);

  // The address may choose the start: report.html#node=<label> or #t=<seconds>.
  var wanted = /node=([^&]+)/.exec(window.location.hash), when = /t=([0-9.eE+-]+)/.exec(window.location.hash);
  var labels = data.nodes.map(function (n) { return n.label; });
  var chosen = wanted ? labels.indexOf(decodeURIComponent(wanted[1])) : -1;
  if (chosen >= 0) {
    if (nFrames) { state.frame = frameAt(data.nodes[chosen].t); }
    state.node = chosen;
    draw();
  } else if (nFrames) {
    showFrame(when ? frameAt(Number(when[1])) : 0);
  } else {
    state.node = data.nodes.findIndex(function (n) { return n.points; });
    draw();
  }
  if (slider) { slider.value = String(state.frame); }
  markNodeButtons();
  measureInk();
  canvas.dataset.state = state.node >= 0 ? "node " + data.nodes[state.node].label : "frame " + state.frame;
}());
