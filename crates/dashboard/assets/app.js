// piezogrip dashboard: the page's behaviour. No framework, no build step, same-origin fetches only.
//
// Every view is a fetch of /api/... built from the controls; changes are debounced, stale
// requests are aborted, and an error body ({error, field, ...}) is shown in place of the view
// with the offending control marked invalid. All numbers come from the server.
"use strict";

(() => {
  const $ = (id) => document.getElementById(id);
  const DEBOUNCE_MS = 250;

  const form = $("loop-form");
  const gainRange = $("gain-range");
  const gainNumber = $("gain-number");
  const rateRange = $("rate-gain-range");
  const rateNumber = $("rate-gain-number");
  const plantInput = $("plant");
  const rateSensorInput = $("rate-sensor");
  const status = $("status");

  const fieldInputs = {
    gain: gainNumber,
    rate_gain: rateNumber,
    plant: plantInput,
    rate_sensor: rateSensorInput,
  };

  // ---------------------------------------------------------------- formatting

  const missing = (x) => x === null || x === undefined;
  const minus = (text) => text.replace(/^-/, "\u2212");
  const num = (x, digits = 4) => (missing(x) || !Number.isFinite(x) ? "∞" : minus(Number(x.toPrecision(digits)).toString()));
  const ms = (s) => (missing(s) ? "—" : Math.abs(s) >= 1 ? `${s.toFixed(3)} s` : `${(s * 1e3).toFixed(2)} ms`);
  const pct = (x) => (missing(x) ? "—" : `${minus(x.toFixed(2))} %`);
  const fixed = (x, d) => (missing(x) ? "—" : minus(x.toFixed(d)));
  // Three decimals for the dominant region, one for the sensor's poles near 42,000 rad/s.
  const coord = (x) => fixed(x, Math.abs(x) >= 1000 ? 1 : 3);

  // ---------------------------------------------------------------- query building

  function loopParams() {
    const p = new URLSearchParams();
    p.set("loop", form.querySelector("input[name=loop]:checked").value);
    p.set("gain", gainNumber.value.trim());
    p.set("rate_gain", rateNumber.value.trim());
    // The defaults are the server's too; send the models only when they were edited.
    if (plantInput.value !== plantInput.dataset.default) p.set("plant", plantInput.value);
    if (rateSensorInput.value !== rateSensorInput.dataset.default) p.set("rate_sensor", rateSensorInput.value);
    return p;
  }

  // ---------------------------------------------------------------- fetching

  const inflight = new Map();

  // Fetches `url` for the view `key`, aborting that view's previous request. Resolves to
  // {ok, status, body} or null when superseded.
  async function request(key, url, as) {
    const previous = inflight.get(key);
    if (previous) previous.abort();
    const controller = new AbortController();
    inflight.set(key, controller);
    try {
      const response = await fetch(url, { signal: controller.signal });
      const isJson = (response.headers.get("content-type") || "").includes("json");
      const body = response.ok && as === "text" ? await response.text()
        : isJson ? await response.json() : { error: await response.text() };
      return { ok: response.ok, status: response.status, body };
    } catch (e) {
      if (e.name === "AbortError") return null;
      return { ok: false, status: 0, body: { error: `request failed: ${e.message}` } };
    } finally {
      if (inflight.get(key) === controller) inflight.delete(key);
    }
  }

  // Shows an error body in a view. A bad loop control is explained once, beside the control
  // (markField); the views then only point there.
  function showError(el, result, { pointToControls = false } = {}) {
    if (!result) return;
    const b = result.body || {};
    let text = b.error || `HTTP ${result.status}`;
    if (result.status === 422) text = `No result: ${text}`;
    if (pointToControls && result.status === 400 && fieldInputs[b.field]) {
      text = `Waiting for a valid ${b.field.replace("_", " ")} (see the controls).`;
    }
    el.textContent = text;
    el.hidden = false;
  }

  function clearError(el) {
    el.hidden = true;
    el.textContent = "";
  }

  function markField(result) {
    for (const input of Object.values(fieldInputs)) input.removeAttribute("aria-invalid");
    const formError = $("form-error");
    clearError(formError);
    if (result && result.status === 400 && result.body && result.body.field) {
      const input = fieldInputs[result.body.field];
      if (input) input.setAttribute("aria-invalid", "true");
      formError.textContent = result.body.error;
      formError.hidden = false;
    }
  }

  function placeSvg(container, svgText) {
    const doc = new DOMParser().parseFromString(svgText, "image/svg+xml");
    const root = doc.documentElement;
    if (root.nodeName !== "svg" || doc.getElementsByTagName("parsererror").length) {
      container.textContent = "The figure could not be read.";
      return;
    }
    const svg = document.importNode(root, true);
    svg.setAttribute("role", "img");
    container.replaceChildren(svg);
    container.classList.remove("stale", "placeholder");
  }

  // ---------------------------------------------------------------- the linear views

  async function updateStep(query) {
    const err = $("step-error");
    const [data, figure] = await Promise.all([
      request("step", `/api/step?${query}`, "json"),
      request("step-svg", `/api/step.svg?${query}`, "text"),
    ]);
    if (!data || !figure) return null;
    markField(data.ok ? null : data);
    const metrics = $("metrics");
    const poleBody = $("poles").querySelector("tbody");
    if (!data.ok) {
      showError(err, data, { pointToControls: true });
      $("step-plot").replaceChildren();
      metrics.dataset.state = "error";
      poleBody.replaceChildren();
      for (const td of metrics.querySelectorAll("td")) td.textContent = "—";
      return data;
    }
    clearError(err);
    const info = data.body.step_info;
    const cells = {
      rise_time: ms(info.rise_time),
      settling_time: ms(info.settling_time),
      overshoot: pct(info.overshoot),
      peak: fixed(info.peak, 4),
      peak_time: ms(info.peak_time),
      steady_state_value: fixed(info.steady_state_value, 4),
      dominant: data.body.dominant
        ? `ζ = ${fixed(data.body.dominant.damping_ratio, 3)}, ωn = ${fixed(data.body.dominant.natural_frequency, 2)} rad/s`
        : "—",
    };
    for (const td of metrics.querySelectorAll("td[data-key]")) td.textContent = cells[td.dataset.key];
    metrics.dataset.state = "ready";
    const rows = data.body.poles
      .slice()
      .sort((a, b) => b.re - a.re || b.im - a.im)
      .map((p) => {
        const tr = document.createElement("tr");
        if (data.body.dominant && p.re === data.body.dominant.re && Math.abs(p.im) === data.body.dominant.im) {
          tr.className = "dominant";
        }
        for (const v of [coord(p.re), `${p.im >= 0 ? "+" : "\u2212"}${coord(Math.abs(p.im))}j`,
          fixed(p.damping_ratio, 4), coord(p.natural_frequency)]) {
          const td = document.createElement("td");
          td.textContent = v;
          tr.appendChild(td);
        }
        return tr;
      });
    poleBody.replaceChildren(...rows);
    if (figure.ok) placeSvg($("step-plot"), figure.body);
    else showError(err, figure);
    return data;
  }

  async function updateLocus(query) {
    const err = $("locus-error");
    const q = new URLSearchParams(query);
    if ($("locus-all").checked) q.set("view", "all");
    const figure = await request("locus", `/api/rlocus.svg?${q}`, "text");
    if (!figure) return;
    if (!figure.ok) {
      showError(err, figure, { pointToControls: true });
      $("locus-plot").replaceChildren();
      return;
    }
    clearError(err);
    placeSvg($("locus-plot"), figure.body);
  }

  async function updateMargins(query) {
    const err = $("margins-error");
    const table = $("margins");
    const data = await request("margins", `/api/margins?${query}`, "json");
    if (!data) return;
    if (!data.ok) {
      showError(err, data, { pointToControls: true });
      for (const td of table.querySelectorAll("td")) td.textContent = "—";
      table.querySelector("td[data-key=stable]").className = "";
      return;
    }
    clearError(err);
    const m = data.body;
    const cells = {
      stable: m.stable ? "stable" : "UNSTABLE",
      gain_margin: m.gain_margin === null ? "∞ (no phase crossover)" : `${num(m.gain_margin)} (${fixed(m.gain_margin_db, 2)} dB)`,
      phase_margin: m.phase_margin === null ? "∞ (no gain crossover)" : `${fixed(m.phase_margin, 2)}°`,
      phase_crossover: m.phase_crossover === null ? "—" : `${num(m.phase_crossover)} rad/s`,
      gain_crossover: m.gain_crossover === null ? "—" : `${num(m.gain_crossover)} rad/s`,
      critical_gain: m.critical_gain === null ? "none in range (stable for all larger K scanned)" : fixed(m.critical_gain, 4),
    };
    for (const td of table.querySelectorAll("td[data-key]")) td.textContent = cells[td.dataset.key];
    table.querySelector("td[data-key=stable]").className = m.stable ? "good" : "bad";
  }

  // The loop controls live in the page's URL too, so a configuration can be bookmarked.
  function restoreFromUrl() {
    const q = new URLSearchParams(location.search);
    const kind = q.get("loop");
    const radio = kind && form.querySelector(`input[name=loop][value="${kind === "fig23" ? "fig23" : "fig1"}"]`);
    if (radio) radio.checked = true;
    if (q.has("gain")) { gainNumber.value = q.get("gain"); gainRange.value = q.get("gain"); }
    if (q.has("rate_gain")) { rateNumber.value = q.get("rate_gain"); rateRange.value = q.get("rate_gain"); }
    if (q.has("plant")) plantInput.value = q.get("plant");
    if (q.has("rate_sensor")) rateSensorInput.value = q.get("rate_sensor");
  }

  function saveToUrl(query) {
    try {
      history.replaceState(null, "", `${location.pathname}?${query}${location.hash}`);
    } catch (_) {
      // Some embedders forbid it; the page works without.
    }
  }

  let pending = null;
  let generation = 0;

  async function updateAll() {
    const mine = ++generation;
    const query = loopParams().toString();
    saveToUrl(query);
    for (const id of ["step-plot", "locus-plot"]) $(id).classList.add("stale");
    status.textContent = "Computing…";
    const started = performance.now();
    const [step] = await Promise.all([updateStep(query), updateLocus(query), updateMargins(query)]);
    if (mine !== generation) return;
    const took = Math.round(performance.now() - started);
    status.textContent = step && step.ok ? `Updated in ${took} ms.` : "Showing the error above.";
  }

  function schedule() {
    clearTimeout(pending);
    pending = setTimeout(updateAll, DEBOUNCE_MS);
  }

  // ---------------------------------------------------------------- controls

  function link(range, number) {
    range.addEventListener("input", () => {
      number.value = range.value;
      schedule();
    });
    number.addEventListener("input", () => {
      const v = Number(number.value);
      if (number.value.trim() !== "" && Number.isFinite(v)) range.value = String(v);
      schedule();
    });
  }
  link(gainRange, gainNumber);
  link(rateRange, rateNumber);

  function setGains(gain, rateGain) {
    gainNumber.value = String(gain);
    gainRange.value = String(gain);
    rateNumber.value = String(rateGain);
    rateRange.value = String(rateGain);
    schedule();
  }

  for (const b of document.querySelectorAll(".presets button")) {
    b.addEventListener("click", () => setGains(Number(b.dataset.gain), Number(b.dataset.rateGain)));
  }
  for (const r of form.querySelectorAll("input[name=loop]")) r.addEventListener("change", schedule);
  plantInput.addEventListener("input", schedule);
  rateSensorInput.addEventListener("input", schedule);
  $("locus-all").addEventListener("change", schedule);
  $("reset-models").addEventListener("click", () => {
    plantInput.value = plantInput.dataset.default;
    rateSensorInput.value = rateSensorInput.dataset.default;
    schedule();
  });
  form.addEventListener("submit", (e) => {
    e.preventDefault();
    updateAll();
  });

  // ---------------------------------------------------------------- simulate

  $("sim-form").addEventListener("submit", async (e) => {
    e.preventDefault();
    const err = $("sim-error");
    const button = $("sim-run");
    const lp = loopParams();
    const q = new URLSearchParams();
    q.set("scenario", $("sim-scenario").value);
    q.set("controller", $("sim-controller").value);
    q.set("loop", lp.get("loop"));
    q.set("gain", lp.get("gain"));
    q.set("rate_gain", lp.get("rate_gain"));
    const tEnd = $("sim-t-end").value.trim();
    if (tEnd !== "") q.set("t_end", tEnd);
    button.disabled = true;
    button.textContent = "Simulating…";
    try {
      // JSON first: the server caches the run, so the figure does not simulate again.
      const data = await request("sim", `/api/simulate?${q}`, "json");
      if (!data) return;
      if (!data.ok) {
        showError(err, data);
        $("sim-summary").hidden = true;
        $("sim-plot").replaceChildren();
        return;
      }
      clearError(err);
      const s = data.body.summary;
      const cells = {
        setpoint: s.setpoint === null ? "— (open loop)" : `${fixed(s.setpoint, 3)} N`,
        peak_force: `${fixed(s.peak_force, 3)} N`,
        final_force: `${fixed(s.final_force, 3)} N`,
        overshoot: pct(s.overshoot),
        rise_time: ms(s.rise_time),
        settling_time: ms(s.settling_time),
        impacts: String(s.impacts),
        contact_losses: String(s.contact_losses),
        max_motor_current: `${fixed(s.max_motor_current, 3)} A`,
        controller: data.body.controller,
      };
      for (const td of $("sim-summary").querySelectorAll("td[data-key]")) td.textContent = cells[td.dataset.key];
      $("sim-summary").hidden = false;
      const figure = await request("sim-svg", `/api/simulate.svg?${q}`, "text");
      if (figure && figure.ok) placeSvg($("sim-plot"), figure.body);
      else showError(err, figure);
    } finally {
      button.disabled = false;
      button.textContent = "Run simulation";
    }
  });

  // ---------------------------------------------------------------- tune

  let tuned = null;

  $("tune-form").addEventListener("submit", async (e) => {
    e.preventDefault();
    const err = $("tune-error");
    const button = $("tune-run");
    const lp = loopParams();
    const q = new URLSearchParams();
    for (const [k, v] of new FormData($("tune-form"))) {
      if (k === "monotonic") q.set(k, "true");
      else q.set(k, String(v).trim());
    }
    for (const k of ["loop", "plant", "rate_sensor"]) if (lp.has(k)) q.set(k, lp.get(k));
    button.disabled = true;
    button.textContent = "Tuning…";
    try {
      const data = await request("tune", `/api/tune?${q}`, "json");
      if (!data) return;
      if (!data.ok) {
        showError(err, data);
        $("tune-result").hidden = true;
        tuned = null;
        return;
      }
      clearError(err);
      const b = data.body.best;
      tuned = b;
      const cells = [
        ["K", fixed(b.gain, 3)],
        ["ℓ", fixed(b.rate_gain, 3)],
        ["Rise time", ms(b.rise_time)],
        ["Settling time", ms(b.settling_time)],
        ["Overshoot", pct(b.overshoot)],
        ["Evaluations", String(data.body.evaluations)],
      ];
      // An optimum on an edge of the box is the box's: say which edge (a wider box may do better).
      const edgeNames = { gain_min: "K = min", gain_max: "K = max", rate_gain_min: "ℓ = min", rate_gain_max: "ℓ = max" };
      const edges = (data.body.edges || []).map((e) => edgeNames[e] || e);
      if (edges.length > 0) cells.push(["Box edge", edges.join(", ")]);
      const head = document.createElement("tr");
      const values = document.createElement("tr");
      for (const [k, v] of cells) {
        const th = document.createElement("th");
        th.textContent = k;
        head.appendChild(th);
        const td = document.createElement("td");
        td.textContent = v;
        values.appendChild(td);
      }
      $("tune-table").querySelector("tbody").replaceChildren(head, values);
      $("tune-result").hidden = false;
    } finally {
      button.disabled = false;
      button.textContent = "Tune";
    }
  });

  $("tune-apply").addEventListener("click", () => {
    if (tuned) setGains(Number(tuned.gain.toPrecision(6)), Number(tuned.rate_gain.toPrecision(6)));
  });

  // ---------------------------------------------------------------- claims

  async function loadClaims() {
    const data = await request("claims", "/api/reproduce", "json");
    const body = $("claims").querySelector("tbody");
    if (!data) return;
    if (!data.ok) {
      showError($("claims-error"), data);
      body.replaceChildren();
      return;
    }
    const rows = data.body.rows.map((c) => {
      const tr = document.createElement("tr");
      for (const [v, cls] of [[c.source], [c.quantity], [c.thesis, "num"], [c.model, "num"],
        [c.verdict, `verdict ${c.verdict_kind}`], [c.note, "note"]]) {
        const td = document.createElement("td");
        td.textContent = v;
        if (cls) td.className = cls;
        tr.appendChild(td);
      }
      return tr;
    });
    body.replaceChildren(...rows);
    $("claims").dataset.state = "ready";
  }

  restoreFromUrl();
  updateAll();
  loadClaims();
})();
