// APPEAL deliberation layer: the page. Plain JavaScript on a canvas, no build step, no libraries.
//
// Data flow: GET /api/map once (map geometry, goals, policies), the map layers as PNG, then one
// WebSocket (/ws) that streams `state` messages (~20 Hz) and `plan` messages (when the HTN plan
// changed). Commands go out as POST /api/command so every refusal comes back with an HTTP status
// and a sentence, which is shown as it is. All text from the server is put in with textContent.
// A server with an access token is opened as /?token=…: the page keeps the token for this tab
// (sessionStorage), takes it out of the address bar, and sends it with every request (the
// Authorization header; the query for the socket and the images, which cannot send headers).
'use strict';
(() => {
  const $ = (id) => document.getElementById(id);
  const TOKEN = (() => {
    const url = new URL(location.href);
    const t = url.searchParams.get('token');
    try {
      if (t) {
        sessionStorage.setItem('appeal-token', t);
        url.searchParams.delete('token');
        history.replaceState(null, '', url.pathname + url.search + url.hash);
      }
      return t || sessionStorage.getItem('appeal-token') || '';
    } catch (e) {
      return t || '';
    }
  })();
  const auth = TOKEN ? { Authorization: `Bearer ${TOKEN}` } : {};
  const withToken = (path) => (TOKEN ? `${path}?token=${encodeURIComponent(TOKEN)}` : path);
  const canvas = $('map');
  const ctx = canvas.getContext('2d');

  const S = {
    map: null,
    state: null,
    plan: null,
    img: { occ: new Image(), seg: new Image() },
    view: { scale: 1, ox: 0, oy: 0 },
    trail: [],
    marks: [],
    socket: null,
    connected: false,
    dirty: true,
    lastPanels: 0,
    keys: { exp: '', aps: '', plan: -1 },
    rows: new Map(),
    drag: null,
  };

  // ---------- geometry: world (m) <-> image pixel (cells, row 0 at top) <-> canvas (CSS px)
  function worldToImg(x, y) {
    const m = S.map;
    const dx = x - m.origin.x, dy = y - m.origin.y;
    const c = Math.cos(m.origin.theta), s = Math.sin(m.origin.theta);
    const gx = (c * dx + s * dy) / m.resolution;
    const gy = (-s * dx + c * dy) / m.resolution;
    return [gx, m.height - gy];
  }
  function imgToWorld(px, py) {
    const m = S.map;
    const gx = px * m.resolution, gy = (m.height - py) * m.resolution;
    const c = Math.cos(m.origin.theta), s = Math.sin(m.origin.theta);
    return [m.origin.x + c * gx - s * gy, m.origin.y + s * gx + c * gy];
  }
  function toScreen(x, y) {
    const [px, py] = worldToImg(x, y);
    return [S.view.ox + S.view.scale * px, S.view.oy + S.view.scale * py];
  }
  function toWorld(sx, sy) {
    return imgToWorld((sx - S.view.ox) / S.view.scale, (sy - S.view.oy) / S.view.scale);
  }
  const ppm = () => S.view.scale / S.map.resolution; // canvas px per metre

  function fit() {
    if (!S.map) return;
    const r = canvas.getBoundingClientRect();
    const pad = 16;
    const scale = Math.min((r.width - 2 * pad) / S.map.width, (r.height - 2 * pad) / S.map.height);
    S.view.scale = scale;
    S.view.ox = (r.width - scale * S.map.width) / 2;
    S.view.oy = (r.height - scale * S.map.height) / 2;
    S.dirty = true;
  }

  function resize() {
    const r = canvas.getBoundingClientRect();
    const dpr = window.devicePixelRatio || 1;
    canvas.width = Math.round(r.width * dpr);
    canvas.height = Math.round(r.height * dpr);
    S.dirty = true;
  }

  // ---------- formatting
  const f1 = (v) => (v == null ? '—' : v.toFixed(1));
  const f2 = (v) => (v == null ? '—' : v.toFixed(2));
  const pt = (p) => `(${p[0].toFixed(2)}, ${p[1].toFixed(2)})`;
  function el(tag, cls, text) {
    const e = document.createElement(tag);
    if (cls) e.className = cls;
    if (text != null) e.textContent = text;
    return e;
  }

  // ---------- messages to the user
  function showError(err, where) {
    const box = $('errors');
    const div = el('div', 'err');
    div.append(el('span', 'code', `${err.status ? err.status + ' ' : ''}${err.code || 'error'}`));
    div.append(el('span', 'msg', err.message || String(err)));
    const x = el('button', 'x', '×');
    x.type = 'button';
    x.title = 'dismiss';
    x.addEventListener('click', () => div.remove());
    div.append(x);
    box.prepend(div);
    while (box.children.length > 4) box.lastChild.remove();
    setTimeout(() => div.remove(), 15000);
    if (where) { S.marks.push({ x: where[0], y: where[1], bad: true, until: performance.now() + 4000 }); S.dirty = true; }
  }
  function showOk(text) {
    const box = $('errors');
    const div = el('div', 'ok', text);
    box.prepend(div);
    while (box.children.length > 4) box.lastChild.remove();
    setTimeout(() => div.remove(), 4000);
  }

  async function command(body, where) {
    try {
      const r = await fetch('/api/command', {
        method: 'POST',
        headers: { 'Content-Type': 'application/json', ...auth },
        body: JSON.stringify(body),
      });
      const j = await r.json().catch(() => null);
      if (!r.ok) {
        showError((j && j.error) || { status: r.status, code: 'http', message: r.statusText }, where);
        return null;
      }
      return j;
    } catch (e) {
      showError({ code: 'network', message: `cannot reach the server: ${e.message}` }, where);
      return null;
    }
  }

  async function addTaskAt(x, y) {
    const mark = { x, y, bad: false, until: performance.now() + 1500 };
    S.marks.push(mark);
    S.dirty = true;
    const j = await command({ cmd: 'add_task', x: +x.toFixed(3), y: +y.toFixed(3) }, [x, y]);
    if (j) showOk(`Task #${j.task.id} added: go to ${pt(j.task.goal)} m`);
  }

  // ---------- the socket
  function connect() {
    const proto = location.protocol === 'https:' ? 'wss' : 'ws';
    const ws = new WebSocket(`${proto}://${location.host}${withToken('/ws')}`);
    S.socket = ws;
    ws.onopen = () => setConn(true);
    ws.onclose = () => { setConn(false); setTimeout(connect, 1000); };
    ws.onerror = () => {};
    ws.onmessage = (ev) => {
      let msg;
      try { msg = JSON.parse(ev.data); } catch (e) { return; }
      if (msg.type === 'state') onState(msg);
      else if (msg.type === 'plan') { S.plan = msg.plan; renderPlan(); }
      else if (msg.type === 'error') showError(msg);
      else if (msg.type === 'hello' && !msg.can_command) {
        $('connText').textContent = 'live · view only (no access token)';
      }
    };
  }
  function setConn(on) {
    S.connected = on;
    $('conn').className = 'dot ' + (on ? 'on' : 'off');
    $('connText').textContent = on ? 'live' : 'reconnecting…';
  }

  function onState(st) {
    S.state = st;
    const last = S.trail[S.trail.length - 1];
    // A remote robot has no ground truth: the page follows the estimate.
    const at = st.truth || st.estimate;
    if (!last || Math.hypot(last[0] - at.x, last[1] - at.y) > 0.03) {
      S.trail.push([at.x, at.y]);
      if (S.trail.length > 1500) S.trail.shift();
    }
    $('clock').textContent = `${st.time.toFixed(1)} s`;
    $('vel').textContent = `${st.velocity.v.toFixed(2)} m/s · ω ${st.velocity.omega.toFixed(2)} rad/s`;
    const pause = $('pause');
    pause.textContent = st.paused ? 'Resume' : 'Pause';
    pause.classList.toggle('paused', st.paused);
    $('achieved').textContent = st.paused ? 'paused' : `achieved ${st.achieved_speed.toFixed(1)}×`;
    if (document.activeElement !== $('speed')) $('speed').value = String(st.speed);
    const pol = $('policy');
    if (document.activeElement !== pol) {
      const want = policyValue(st.policy);
      if (want && pol.value !== want) pol.value = want;
    }
    // Learning while working: the status line, and a failure to save what was learned (the
    // robot goes on; the server tries again after the next task).
    const learning = $('learning');
    learning.parentElement.classList.toggle('hidden', !st.learning);
    if (st.learning) learning.textContent = st.learning;
    const fault = $('fault');
    const trouble = st.fault || (st.learning_error && `Not saved yet: ${st.learning_error}`);
    fault.classList.toggle('hidden', !trouble);
    if (trouble) fault.textContent = trouble;
    if ($('follow').checked && S.map) {
      const r = canvas.getBoundingClientRect();
      const [sx, sy] = toScreen(at.x, at.y);
      S.view.ox += r.width / 2 - sx;
      S.view.oy += r.height / 2 - sy;
    }
    S.dirty = true;
    const now = performance.now();
    if (now - S.lastPanels > 200) { S.lastPanels = now; renderPanels(); }
  }

  function policyValue(name) {
    if (!name) return null;
    // A learning robot's policy is the menu's one with -ONLINE (PROJ-ONLINE).
    const n = name.toLowerCase().replace(/-online$/, '');
    if (n === 'proj') return 'proj';
    const m = n.match(/^proj\((\d+)\)$/);
    if (m) return `proj:${m[1]}`;
    return n;
  }

  // ---------- side panels
  function renderPanels() {
    renderTasks();
    renderExpansion();
    renderApproaches();
  }

  function taskRow(t) {
    let tr = S.rows.get(t.id);
    if (!tr) {
      tr = document.createElement('tr');
      for (let i = 0; i < 7; i++) tr.append(document.createElement('td'));
      tr.children[3].className = tr.children[4].className = tr.children[5].className = 'num mono';
      S.rows.set(t.id, tr);
    }
    return tr;
  }
  function renderTasks() {
    const st = S.state;
    const body = $('taskRows');
    const all = st.tasks.concat(st.finished);
    const keep = new Set(all.map((t) => t.id));
    for (const [id, tr] of S.rows) if (!keep.has(id)) { tr.remove(); S.rows.delete(id); }
    let queuePos = 0;
    for (const t of all) {
      const tr = taskRow(t);
      const open = t.state === 'queued' || t.state === 'running';
      tr.className = t.state === 'running' ? 'running' : open ? 'queued' : 'finished';
      tr.dataset.id = t.id;
      tr.dataset.state = t.state;
      const c = tr.children;
      c[0].textContent = t.id;
      c[1].textContent = '';
      c[1].append(el('div', null, t.name));
      // Clicked tasks are named by their point already.
      if (!t.name.startsWith('(')) c[1].append(el('div', 'goal mono', `→ ${pt(t.goal)} m`));
      c[1].title = t.reason ? `${t.state}: ${t.reason}` : '';
      c[2].textContent = '';
      const b = el('span', 'badge ' + t.state, t.state === 'queued' ? `queued ${++queuePos}` : t.state);
      if (t.reason) b.title = t.reason;
      c[2].append(b);
      if (t.reason && !open) c[2].append(el('div', 'goal', t.reason.length > 60 ? t.reason.slice(0, 60) + '…' : t.reason));
      // The ETA: predicted at the start (running, finished) or projected by a reorder (queued),
      // with its 80 % interval when the model has calibrated ones.
      const pred = t.predicted_at_start != null ? t.predicted_at_start : t.projected;
      const iv = t.predicted_at_start != null ? t.predicted_interval : t.projected_interval;
      c[3].textContent = pred == null ? '—' : pred.toFixed(1) + (iv ? ` [${iv[0].toFixed(0)}, ${iv[1].toFixed(0)}]` : '');
      c[3].title = pred == null
        ? 'no prediction: this policy does not project with a learned model'
        : t.predicted_at_start == null
          ? 'projected time from the task before it (queue reordered by projected time)'
          : `predicted at the start${iv ? ', 80 % interval' : ' (the model has no calibrated interval)'}; now ${f1(t.predicted_now)} s`;
      c[4].textContent = t.elapsed == null ? '—' : t.elapsed.toFixed(1);
      c[5].textContent = t.actual == null ? '—' : t.actual.toFixed(1);
      c[5].title = t.actual == null ? '' : `${t.approaches} ApproachPoints, ${t.recoveries} recoveries, ${f1(t.distance)} m driven`;
      if (open && !c[6].firstChild) {
        const btn = el('button', null, 'Cancel');
        btn.type = 'button';
        btn.dataset.cancel = t.id;
        btn.title = t.state === 'running' ? 'Stop the robot and drop this task' : 'Remove from the queue';
        c[6].append(btn);
      } else if (!open && c[6].firstChild) {
        c[6].textContent = '';
      }
      body.append(tr); // keeps rows in order: running, queued, finished (newest first)
    }
  }

  function renderExpansion() {
    const e = S.state.expansion;
    const key = e ? `${e.task}:${e.time}:${e.attempt}` : '';
    if (key === S.keys.exp) return;
    S.keys.exp = key;
    const sum = $('expSummary'), table = $('candTable'), rows = $('candRows'), proj = $('projSummary');
    rows.textContent = '';
    proj.textContent = '';
    if (!e) {
      sum.textContent = S.state.tasks.length ? 'Waiting for the first expansion…' : 'No task running.';
      table.classList.add('hidden');
      return;
    }
    table.classList.remove('hidden');
    const why = e.attempt === 0 ? 'the policy’s choice' : `alternative ${e.attempt} after a failure`;
    sum.textContent = `Task #${e.task} at t = ${e.time.toFixed(1)} s from ${pt([e.pose.x, e.pose.y])} m · optimal path to the goal ${e.path_length.toFixed(1)} m · ${why}`;
    const p = e.projection;
    for (const c of e.candidates) {
      const tr = document.createElement('tr');
      if (c.index === e.chosen) tr.className = 'chosen';
      tr.append(el('td', null, `${c.distance} m${c.reaches_goal ? ' (goal)' : ''}`));
      tr.append(el('td', null, pt(c.target)));
      tr.append(el('td', null, pt(c.end)));
      const step = p && p.sequence.length && p.sequence[0] === c.index ? p.step_predictions[0] : null;
      tr.append(el('td', 'num', step == null ? '—' : step.toFixed(1)));
      tr.append(el('td', 'tag', c.index === e.chosen ? 'chosen' : 'alternative'));
      rows.append(tr);
    }
    if (p) {
      proj.className = 'small';
      const seq = p.sequence.map((i) => `${S.map.expansions[i]} m`).join(' → ');
      const gain = p.predicted_default - p.predicted_total;
      proj.append(el('span', null, 'Projected sequence '));
      proj.append(el('b', null, seq));
      proj.append(el('span', null, `: ${p.predicted_total.toFixed(1)} s to the goal (default expansions only: ${p.predicted_default.toFixed(1)} s, ${gain >= 0 ? 'saves' : 'costs'} ${Math.abs(gain).toFixed(1)} s). Searched ${p.nodes} nodes in ${(p.micros / 1000).toFixed(1)} ms${S.map.model ? ' with the ' + S.map.model : ''}.`));
    } else {
      proj.className = 'small dim';
      if (S.map.model && S.state.policy.startsWith('PROJ')) {
        proj.textContent = 'No projection for this expansion (an alternative after a failure, or the projection came late).';
        return;
      }
      if (S.state.learning) {
        proj.textContent = S.state.policy.startsWith('PROJ')
          ? 'No projection for this expansion: the learning robot explored, or has no model yet (it expands by DEFAULT until its first refit).'
          : `No projection: ${S.state.policy} chooses without projecting; pick proj to project with the model it learns.`;
        return;
      }
      proj.textContent = `No projection: ${S.state.policy} chooses without a learned model. Start the server with --policy proj --model model.json to see projected alternatives with predicted times.`;
    }
  }

  function renderApproaches() {
    const aps = S.state.approaches;
    const key = aps.length ? `${aps[0].task}:${aps[0].seq}:${aps.length}` : '';
    if (key === S.keys.aps) return;
    S.keys.aps = key;
    const body = $('apRows');
    body.textContent = '';
    for (const a of aps) {
      const tr = document.createElement('tr');
      tr.append(el('td', null, `#${a.task}`));
      tr.append(el('td', null, String(a.seq)));
      tr.append(el('td', null, `${a.expansion} m`));
      tr.append(el('td', 'num', a.predicted == null ? '—' : a.predicted.toFixed(1)));
      const d = el('td', 'num' + (a.failure ? ' bad' : ''), a.duration.toFixed(1));
      if (a.failure) d.title = `failed: ${a.failure}`;
      tr.append(d);
      tr.append(el('td', a.failure ? 'bad' : null, a.failure ? `${a.methods.join(', ')} ✗ ${a.failure}` : a.methods.join(', ')));
      body.append(tr);
    }
  }

  const ICON = { running: '▶', done: '✓', failed: '✗', cancelled: '⊘', pending: '○', expanded: '▾' };
  function renderPlan() {
    const tree = $('planTree');
    const plan = S.plan;
    tree.textContent = '';
    if (!plan) {
      $('planMeta').textContent = '';
      tree.append(el('div', 'dim', 'No plan yet: add a navigation task.'));
      return;
    }
    $('planMeta').textContent = `task #${plan.task} · ${plan.state}${plan.failure ? ' (' + plan.failure + ')' : ''} · ${plan.total_nodes} nodes`;
    const kids = new Map();
    const byId = new Map();
    for (const n of plan.nodes) {
      byId.set(n.id, n);
      if (n.parent != null) {
        if (!kids.has(n.parent)) kids.set(n.parent, []);
        kids.get(n.parent).push(n);
      }
    }
    const root = plan.nodes[0];
    const now = S.state ? S.state.time : 0;
    let runningRow = null;
    // Iterative depth-first walk; MDPgoto's recursive MDPgoto is drawn at its parent's indent
    // (marked ↳) so a long drive reads as a list of ApproachPoints, not a staircase.
    const stack = [{ n: root, indent: 0, tail: false }];
    let elidedShown = false;
    while (stack.length) {
      const { n, indent, tail } = stack.pop();
      // A recursive MDPgoto that simply went on adds nothing to read: its ApproachPoint follows
      // at the same indent. Shown when it is the next to expand, used an alternative, or failed.
      const quiet = tail && n.attempt === 0 && n.status !== 'failed' && n.status !== 'pending';
      if (!quiet) {
        const row = el('div', 'node ' + n.status);
        row.style.paddingLeft = `${6 + indent * 16}px`;
        row.append(el('span', 'ic', ICON[n.status] || '·'));
        const next = n.status === 'pending' && n.kind === 'MDPgoto' ? '  (expanded when it comes up)' : '';
        row.append(el('span', 't', (tail ? '↳ ' : '') + n.task + next));
        if (!n.elementary && n.method != null && n.attempt > 0) {
          const label = `alternative ${n.attempt}${n.alternatives ? ' of ' + (n.alternatives - 1) : ''}: ${n.method}`;
          const m = el('span', 'meth alt', label);
          if (n.failed_attempts.length) m.title = 'failed before: ' + n.failed_attempts.map(([l, f]) => `${l} (${f || 'failed'})`).join(', ');
          row.append(m);
        }
        let when = '';
        if (n.start != null && n.end != null) when = `${(n.end - n.start).toFixed(1)} s`;
        else if (n.start != null) when = `${(now - n.start).toFixed(1)} s…`;
        row.append(el('span', 'when', when));
        if (n.failure) row.title = `failed: ${n.failure}`;
        tree.append(row);
        if (n.id === plan.running) runningRow = row;
      }
      if (n === root && plan.hidden_approaches > 0 && !elidedShown) {
        elidedShown = true;
        const e = el('div', 'elided', `… ${plan.hidden_approaches} earlier ApproachPoints finished`);
        e.style.paddingLeft = `${22}px`;
        tree.append(e);
      }
      let children = kids.get(n.id) || [];
      // A finished ApproachPoint that needed no alternative is one line.
      if (n.kind === 'ApproachPoint' && n.status === 'done' && n.failed_attempts.length === 0) children = [];
      for (let i = children.length - 1; i >= 0; i--) {
        const c = children[i];
        const flat = n.kind === 'MDPgoto' && c.kind === 'MDPgoto' && i === children.length - 1 && children.length > 1;
        stack.push({ n: c, indent: flat ? indent : indent + 1, tail: flat });
      }
    }
    if (runningRow && !tree.matches(':hover')) runningRow.scrollIntoView({ block: 'nearest' });
  }

  // ---------- drawing
  function draw() {
    requestAnimationFrame(draw);
    for (const m of S.marks) if (m.until < performance.now()) S.dirty = true;
    S.marks = S.marks.filter((m) => m.until >= performance.now());
    if (!S.dirty || !S.map) return;
    S.dirty = false;
    const dpr = window.devicePixelRatio || 1;
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    const r = canvas.getBoundingClientRect();
    ctx.clearRect(0, 0, r.width, r.height);
    const img = $('showSeg').checked ? S.img.seg : S.img.occ;
    if (img.complete && img.naturalWidth) {
      ctx.imageSmoothingEnabled = S.view.scale < 2;
      ctx.drawImage(img, S.view.ox, S.view.oy, S.map.width * S.view.scale, S.map.height * S.view.scale);
      ctx.strokeStyle = '#7d8694';
      ctx.lineWidth = 1;
      ctx.strokeRect(S.view.ox, S.view.oy, S.map.width * S.view.scale, S.map.height * S.view.scale);
    }
    drawGoals();
    const st = S.state;
    if (st) {
      drawBoxes(st.boxes);
      drawTrail();
      if (st.expansion) drawExpansion(st.expansion);
      drawTaskPins(st.tasks);
      drawPeople(st.people);
      if ($('showScan').checked) drawScan(st);
      drawRobot(st);
    }
    drawMarks();
    updateScale();
  }

  function line(points, colour, width, dash) {
    if (points.length < 2) return;
    ctx.beginPath();
    points.forEach(([x, y], i) => {
      const [sx, sy] = toScreen(x, y);
      if (i === 0) ctx.moveTo(sx, sy); else ctx.lineTo(sx, sy);
    });
    ctx.strokeStyle = colour;
    ctx.lineWidth = width;
    ctx.setLineDash(dash || []);
    ctx.lineJoin = 'round';
    ctx.stroke();
    ctx.setLineDash([]);
  }
  function disc(x, y, rpx, fill, stroke, width) {
    const [sx, sy] = toScreen(x, y);
    ctx.beginPath();
    ctx.arc(sx, sy, rpx, 0, 2 * Math.PI);
    if (fill) { ctx.fillStyle = fill; ctx.fill(); }
    if (stroke) { ctx.strokeStyle = stroke; ctx.lineWidth = width || 1; ctx.stroke(); }
  }
  function label(x, y, text, colour, dx, dy, bold) {
    const [sx, sy] = toScreen(x, y);
    ctx.font = `${bold ? '600 ' : ''}11px system-ui, "DejaVu Sans", sans-serif`;
    ctx.lineWidth = 3;
    ctx.strokeStyle = 'rgba(255,255,255,0.92)';
    ctx.strokeText(text, sx + dx, sy + dy);
    ctx.fillStyle = colour;
    ctx.fillText(text, sx + dx, sy + dy);
  }

  function drawGoals() {
    for (const g of S.map.goals) {
      const [sx, sy] = toScreen(g.x, g.y);
      ctx.beginPath();
      ctx.moveTo(sx, sy - 5); ctx.lineTo(sx + 4, sy); ctx.lineTo(sx, sy + 5); ctx.lineTo(sx - 4, sy);
      ctx.closePath();
      ctx.fillStyle = '#444';
      ctx.fill();
      if (S.view.scale > 0.6) label(g.x, g.y, g.name, '#333', 6, 4);
    }
  }
  function drawBoxes(boxes) {
    const th = S.map.origin.theta, c = Math.cos(th), s = Math.sin(th);
    for (const b of boxes) {
      const corners = [[-1, -1], [1, -1], [1, 1], [-1, 1]].map(([u, v]) => {
        const lx = u * b.width / 2, ly = v * b.depth / 2;
        return toScreen(b.x + c * lx - s * ly, b.y + s * lx + c * ly);
      });
      ctx.beginPath();
      corners.forEach(([x, y], i) => (i ? ctx.lineTo(x, y) : ctx.moveTo(x, y)));
      ctx.closePath();
      ctx.fillStyle = '#9c6b30';
      ctx.fill();
      ctx.strokeStyle = '#5e3d14';
      ctx.lineWidth = 1;
      ctx.stroke();
    }
  }
  function drawTrail() {
    line(S.trail, 'rgba(31, 95, 191, 0.35)', 2);
  }
  function drawExpansion(e) {
    line(e.path, '#2b7de9', 2.5);
    const p = e.projection;
    const k = ppm();
    if ($('showAlt').checked) {
      for (const c of e.candidates) {
        if (c.index === e.chosen) continue;
        line([c.target, c.end], 'rgba(122, 79, 196, 0.6)', 1, [2, 2]);
        disc(c.target[0], c.target[1], 5, '#fff', '#7a4fc4', 1.5);
        label(c.target[0], c.target[1], `${c.distance} m`, '#5b3597', 7, -6);
      }
      if (p && p.waypoints.length) {
        const pts = [[e.pose.x, e.pose.y]].concat(p.waypoints);
        line(pts, '#7a4fc4', 2, [6, 4]);
        p.waypoints.forEach((w, i) => {
          disc(w[0], w[1], 3.5, '#7a4fc4');
          const step = p.step_predictions[i];
          if (step != null) label(w[0], w[1], `${i + 1}: ${step.toFixed(1)} s`, '#5b3597', 6, 12);
        });
      }
    }
    const ch = e.candidates.find((c) => c.index === e.chosen);
    if (ch) {
      const [sx, sy] = toScreen(ch.target[0], ch.target[1]);
      const rr = Math.max(4, ch.precision * k);
      ctx.beginPath();
      ctx.arc(sx, sy, rr, 0, 2 * Math.PI);
      ctx.strokeStyle = '#c2187a';
      ctx.lineWidth = 2;
      ctx.setLineDash([4, 3]);
      ctx.stroke();
      ctx.setLineDash([]);
      ctx.beginPath();
      ctx.moveTo(sx - 8, sy); ctx.lineTo(sx + 8, sy); ctx.moveTo(sx, sy - 8); ctx.lineTo(sx, sy + 8);
      ctx.lineWidth = 2;
      ctx.stroke();
      disc(ch.end[0], ch.end[1], 2.5, '#c2187a');
      label(ch.target[0], ch.target[1], `T · ${ch.distance} m`, '#c2187a', 9, -8, true);
    }
  }
  function drawTaskPins(tasks) {
    tasks.forEach((t, i) => {
      const [sx, sy] = toScreen(t.goal[0], t.goal[1]);
      const col = t.state === 'running' ? '#c2187a' : '#4a5870';
      ctx.beginPath();
      ctx.moveTo(sx, sy);
      ctx.lineTo(sx - 6, sy - 12);
      ctx.arc(sx, sy - 15, 7, Math.PI * 0.8, Math.PI * 0.2, false);
      ctx.closePath();
      ctx.fillStyle = col;
      ctx.fill();
      ctx.fillStyle = '#fff';
      ctx.font = '600 10px system-ui, sans-serif';
      ctx.textAlign = 'center';
      ctx.fillText(String(i + 1), sx, sy - 11.5);
      ctx.textAlign = 'start';
      label(t.goal[0], t.goal[1], `#${t.id} ${t.name}`, col, 9, -12);
    });
  }
  function drawPeople(people) {
    const k = ppm();
    for (const p of people) {
      disc(p.x, p.y, Math.max(3, p.r * k), 'rgba(46, 158, 91, 0.8)', '#1c6b3b', 1.5);
      if (Math.hypot(p.vx, p.vy) > 0.05) line([[p.x, p.y], [p.x + p.vx, p.y + p.vy]], '#1c6b3b', 2);
    }
  }
  function drawScan(st) {
    const s = st.scan, e = st.estimate;
    ctx.fillStyle = '#d62828';
    for (let i = 0; i < s.ranges.length; i++) {
      const r = s.ranges[i];
      if (!(r < s.range_max)) continue;
      const a = e.theta + s.angle_min + i * s.angle_increment;
      const [sx, sy] = toScreen(e.x + r * Math.cos(a), e.y + r * Math.sin(a));
      ctx.fillRect(sx - 1.5, sy - 1.5, 3, 3);
    }
  }
  function drawRobot(st) {
    const k = ppm();
    const rr = Math.max(4, S.map.robot_radius * k);
    const t = st.truth || st.estimate, e = st.estimate;
    // Estimate: dashed outline with heading.
    const [ex, ey] = toScreen(e.x, e.y);
    ctx.beginPath();
    ctx.arc(ex, ey, rr, 0, 2 * Math.PI);
    ctx.setLineDash([4, 3]);
    ctx.strokeStyle = '#e67e00';
    ctx.lineWidth = 2;
    ctx.stroke();
    ctx.setLineDash([]);
    const [ehx, ehy] = toScreen(e.x + 1.6 * S.map.robot_radius * Math.cos(e.theta), e.y + 1.6 * S.map.robot_radius * Math.sin(e.theta));
    ctx.beginPath(); ctx.moveTo(ex, ey); ctx.lineTo(ehx, ehy); ctx.stroke();
    // Truth: filled disc with heading.
    disc(t.x, t.y, rr, 'rgba(31, 95, 191, 0.9)', '#0b2a5c', 1.5);
    const [tx, ty] = toScreen(t.x, t.y);
    const [hx, hy] = toScreen(t.x + S.map.robot_radius * Math.cos(t.theta), t.y + S.map.robot_radius * Math.sin(t.theta));
    ctx.beginPath(); ctx.moveTo(tx, ty); ctx.lineTo(hx, hy);
    ctx.strokeStyle = '#fff'; ctx.lineWidth = 2; ctx.stroke();
  }
  function drawMarks() {
    for (const m of S.marks) {
      const [sx, sy] = toScreen(m.x, m.y);
      ctx.beginPath();
      if (m.bad) {
        ctx.moveTo(sx - 7, sy - 7); ctx.lineTo(sx + 7, sy + 7); ctx.moveTo(sx + 7, sy - 7); ctx.lineTo(sx - 7, sy + 7);
        ctx.strokeStyle = '#c62828'; ctx.lineWidth = 3;
      } else {
        ctx.arc(sx, sy, 9, 0, 2 * Math.PI);
        ctx.strokeStyle = '#c2187a'; ctx.lineWidth = 2;
      }
      ctx.stroke();
    }
  }
  function updateScale() {
    const k = ppm();
    const nice = [0.5, 1, 2, 5, 10, 20, 50, 100];
    const m = nice.find((v) => v * k >= 70) || nice[nice.length - 1];
    $('scaleBar').style.width = `${Math.round(m * k)}px`;
    $('scaleText').textContent = `${m} m`;
  }

  // ---------- input on the map
  canvas.addEventListener('mousedown', (ev) => {
    S.drag = { x: ev.clientX, y: ev.clientY, ox: S.view.ox, oy: S.view.oy, moved: false };
  });
  window.addEventListener('mousemove', (ev) => {
    if (S.map) {
      const r = canvas.getBoundingClientRect();
      const inside = ev.clientX >= r.left && ev.clientX <= r.right && ev.clientY >= r.top && ev.clientY <= r.bottom;
      if (inside) {
        const [x, y] = toWorld(ev.clientX - r.left, ev.clientY - r.top);
        $('cursor').textContent = `x ${x.toFixed(2)} m · y ${y.toFixed(2)} m`;
      }
    }
    const d = S.drag;
    if (!d) return;
    const dx = ev.clientX - d.x, dy = ev.clientY - d.y;
    if (Math.hypot(dx, dy) > 4) d.moved = true;
    if (d.moved) {
      $('follow').checked = false;
      S.view.ox = d.ox + dx;
      S.view.oy = d.oy + dy;
      S.dirty = true;
    }
  });
  window.addEventListener('mouseup', (ev) => {
    const d = S.drag;
    S.drag = null;
    if (!d || d.moved || !S.map || ev.target !== canvas) return;
    const r = canvas.getBoundingClientRect();
    const [x, y] = toWorld(ev.clientX - r.left, ev.clientY - r.top);
    addTaskAt(x, y);
  });
  canvas.addEventListener('wheel', (ev) => {
    ev.preventDefault();
    const r = canvas.getBoundingClientRect();
    const mx = ev.clientX - r.left, my = ev.clientY - r.top;
    const f = Math.pow(1.0015, -ev.deltaY);
    const scale = Math.min(40, Math.max(0.05, S.view.scale * f));
    const g = scale / S.view.scale;
    S.view.ox = mx - (mx - S.view.ox) * g;
    S.view.oy = my - (my - S.view.oy) * g;
    S.view.scale = scale;
    S.dirty = true;
  }, { passive: false });

  // ---------- controls
  $('pause').addEventListener('click', () => command({ cmd: S.state && S.state.paused ? 'resume' : 'pause' }));
  $('speed').addEventListener('change', (ev) => command({ cmd: 'speed', factor: parseFloat(ev.target.value) }));
  $('policy').addEventListener('change', async (ev) => {
    const j = await command({ cmd: 'policy', name: ev.target.value });
    if (j) showOk(`Expansion policy ${j.policy} from the next expansion on`);
    else if (S.state) ev.target.value = policyValue(S.state.policy);
  });
  $('addForm').addEventListener('submit', async (ev) => {
    ev.preventDefault();
    const name = $('goalSelect').value;
    if (!name) return;
    const j = await command({ cmd: 'add_goal', goal: name });
    if (j) showOk(`Task #${j.task.id} added: go to ${j.task.name}`);
  });
  $('reorder').addEventListener('click', async () => {
    const j = await command({ cmd: 'reorder' });
    if (j) showOk(j.order.length ? `Queue reordered by projected time: #${j.order.join(', #')}` : 'Nothing queued to reorder');
  });
  $('taskRows').addEventListener('click', (ev) => {
    const id = ev.target && ev.target.dataset && ev.target.dataset.cancel;
    if (id) command({ cmd: 'cancel', id: parseInt(id, 10) });
  });
  for (const id of ['showSeg', 'showScan', 'showAlt']) $(id).addEventListener('change', () => { S.dirty = true; segLegend(); });
  $('fit').addEventListener('click', () => { $('follow').checked = false; fit(); });
  window.addEventListener('resize', () => { resize(); });

  function segLegend() {
    const box = $('segLegend');
    box.classList.toggle('hidden', !$('showSeg').checked);
  }

  // ---------- start
  async function init() {
    resize();
    let info;
    try {
      const r = await fetch('/api/map', { headers: auth });
      info = await r.json();
      if (!r.ok) {
        showError((info && info.error) || { status: r.status, code: 'http', message: r.statusText });
        return;
      }
    } catch (e) {
      showError({ code: 'network', message: `cannot load the map: ${e.message}` });
      return;
    }
    S.map = info;
    $('mapName').textContent = `${info.name} · ${(info.width * info.resolution).toFixed(1)} × ${(info.height * info.resolution).toFixed(1)} m · ${info.resolution} m/cell · simulation seed ${info.seed}`;
    const gs = $('goalSelect');
    if (!info.goals.length) gs.append(el('option', null, 'no named goals'));
    for (const g of info.goals) {
      const o = el('option', null, `${g.name}  (${g.x.toFixed(1)}, ${g.y.toFixed(1)})`);
      o.value = g.name;
      gs.append(o);
    }
    const pol = $('policy');
    const labels = { default: 'DEFAULT', random: 'RANDOM', coded: 'CODED', 'proj:1': 'PROJ(1)', proj: 'PROJ' };
    for (const p of info.policies) {
      const o = el('option', null, labels[p] || p.toUpperCase());
      o.value = p;
      pol.append(o);
    }
    const seg = $('segLegend');
    seg.append(el('div', 'lg-title', 'Passage segmentation (Fig. 3)'));
    for (const c of info.segmentation) {
      const row = el('div', 'lg');
      const sw = el('span', 'sw');
      sw.style.background = c.colour;
      row.append(sw, el('span', null, `${c.name} · ${c.area_m2.toFixed(0)} m²`));
      seg.append(row);
    }
    S.img.occ.onload = S.img.seg.onload = () => { S.dirty = true; };
    S.img.occ.src = withToken('/map.png');
    S.img.seg.src = withToken('/segmentation.png');
    fit();
    connect();
    requestAnimationFrame(draw);
    window.appeal.ready = true;
  }

  // Hooks for the browser test and for the curious: where a map point is on the screen.
  window.appeal = {
    ready: false,
    worldToClient(x, y) {
      const r = canvas.getBoundingClientRect();
      const [sx, sy] = toScreen(x, y);
      return { x: r.left + sx, y: r.top + sy };
    },
    state: () => S.state,
    plan: () => S.plan,
  };
  init();
})();
