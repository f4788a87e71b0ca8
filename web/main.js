// The page: controls, the frame loop, dropped glTF files, and the test mode tests/browser.rs drives.
//
// URL parameters (all optional): scene=lab|stress|sphere, lights=N, culling=depth-mask|clusters|auto|tiles|brute,
// tile=8|16|32, heatmap=1, turn=0, drop=URL (a glTF/GLB file fetched and dropped on
// the picture through the page's own drop handler), width=W&height=H (a fixed canvas size in pixels instead of the window's),
// and for tests report=PATH&frames=N: after N frames drawn, the canvas and the status are POSTed to PATH as JSON
// ({status, png: data URL}); timing=N with report POSTs after N more frames so that their times are in the status.
import init, { App } from './tilelight_web.js';

const params = new URLSearchParams(location.search);
const $ = (id) => document.getElementById(id);
const canvas = $('canvas');
const fixed = params.has('width') && params.has('height');
const report = params.get('report');

function say(text) { $('message').textContent = text; }

async function post(body) {
  await fetch(report, { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify(body) });
}

// The first failure is the one reported (a failed POST must not post again).
let failed = false;
function fail(e) {
  const text = String(e && e.message ? e.message : e);
  say('error: ' + text);
  console.error(e);
  if (report && !failed) post({ error: text }).catch(() => {});
  failed = true;
}
window.addEventListener('error', (e) => fail(e.error || e.message));
window.addEventListener('unhandledrejection', (e) => fail(e.reason));

function sizeCanvas() {
  if (fixed) {
    canvas.width = Number(params.get('width'));
    canvas.height = Number(params.get('height'));
    canvas.style.width = canvas.width + 'px';
    canvas.style.height = canvas.height + 'px';
  } else {
    const r = canvas.getBoundingClientRect();
    canvas.width = Math.max(1, Math.round(r.width * devicePixelRatio));
    canvas.height = Math.max(1, Math.round(r.height * devicePixelRatio));
  }
}

async function main() {
  if (!navigator.gpu) throw new Error('this browser has no WebGPU (navigator.gpu is missing)');
  await init();
  sizeCanvas();
  const app = await App.create(canvas);
  // wgpu names a browser's adapter by its description, which browsers leave empty: ask the page's own.
  const info = (await navigator.gpu.requestAdapter())?.info;
  if (info) app.set_adapter_name([info.vendor, info.architecture, info.device, info.description].filter(Boolean).join(' '));

  // Controls, from the URL first.
  for (const [id, key] of [['scene', 'scene'], ['lights', 'lights'], ['culling', 'culling'], ['tile', 'tile']]) {
    if (params.has(key)) $(id).value = params.get(key);
  }
  if (params.has('heatmap')) $('heatmap').checked = params.get('heatmap') === '1';
  if (params.has('turn')) $('turn').checked = params.get('turn') !== '0';
  if (!params.has('lights') && $('scene').value === 'sphere') $('lights').value = 100000;

  const lights = () => Math.max(0, Math.min(1000000, Number($('lights').value) || 0));
  // A refused control is said and the page goes on; a test's page reports it.
  const guard = (f) => { try { f(); } catch (e) { if (report) fail(e); else say('error: ' + (e.message || e)); } };
  // Bumped by every scene change: a file still loading when the scene changed is dropped.
  let generation = 0;
  const applyScene = () => guard(() => { generation += 1; app.set_scene($('scene').value, lights()); say(''); });
  const applyCulling = () => guard(() => {
    const c = $('culling').value;
    app.set_tiled(c !== 'brute');
    if (c !== 'brute') app.set_culling(c);
  });
  $('scene').addEventListener('change', () => {
    if ($('scene').value === 'sphere' && lights() < 1000) $('lights').value = 100000;
    if ($('scene').value === 'stress' && (lights() > 100000 || lights() === 0)) $('lights').value = 1024;
    applyScene();
  });
  $('lights').addEventListener('change', () => guard(() => app.set_lights(lights())));
  $('culling').addEventListener('change', applyCulling);
  $('tile').addEventListener('change', () => guard(() => app.set_tile_size(Number($('tile').value))));
  $('heatmap').addEventListener('change', () => app.set_heatmap($('heatmap').checked));
  $('turn').addEventListener('change', () => app.set_turning($('turn').checked));
  applyScene();
  applyCulling();
  app.set_tile_size(Number($('tile').value));
  app.set_heatmap($('heatmap').checked);
  // A test's frames are of a still camera, as `tilelight render` draws.
  app.set_turning(!report && $('turn').checked);

  // Dragging turns the camera.
  let last = null;
  canvas.addEventListener('pointerdown', (e) => { last = [e.clientX, e.clientY]; canvas.setPointerCapture(e.pointerId); });
  for (const end of ['pointerup', 'pointercancel', 'lostpointercapture']) canvas.addEventListener(end, () => { last = null; });
  canvas.addEventListener('pointermove', (e) => {
    if (!last) return;
    app.drag((e.clientX - last[0]) * devicePixelRatio, (e.clientY - last[1]) * devicePixelRatio);
    last = [e.clientX, e.clientY];
  });

  // A dropped glTF file.
  const view = $('view');
  view.addEventListener('dragover', (e) => { e.preventDefault(); view.classList.add('dragging'); });
  view.addEventListener('dragleave', () => view.classList.remove('dragging'));
  let dropped = Promise.resolve();
  view.addEventListener('drop', (e) => {
    e.preventDefault();
    view.classList.remove('dragging');
    const file = e.dataTransfer.files[0];
    if (file) dropped = load(file);
  });
  async function load(file) {
    const mine = ++generation;
    try {
      const bytes = new Uint8Array(await file.arrayBuffer());
      // A later drop or scene change wins over this one.
      if (mine !== generation) return;
      const notes = app.load_gltf(bytes, file.name);
      // The file's own lights; the field then adds lights scattered in its bounds.
      $('lights').value = 0;
      let option = $('scene').querySelector('option[value=file]');
      if (!option) $('scene').append(option = new Option('', 'file'));
      option.textContent = `file: ${file.name}`;
      option.disabled = true;
      $('scene').value = 'file';
      say(`${file.name} loaded` + (notes ? '\n' + notes : ''));
    } catch (err) {
      if (report) throw err;
      say(`${file.name}: ${err.message || err}\n(the page reads .glb files, and .gltf files whose buffers and images are embedded)`);
    }
  }
  if (params.has('drop')) {
    // As a person's drop: a DragEvent carrying the file, handled by the listener above.
    const url = params.get('drop');
    const response = await fetch(url);
    if (!response.ok) throw new Error(`${url}: HTTP ${response.status}`);
    const data = new DataTransfer();
    data.items.add(new File([await response.arrayBuffer()], url.split('/').pop()));
    view.dispatchEvent(new DragEvent('drop', { dataTransfer: data, bubbles: true, cancelable: true }));
    await dropped;
  }

  if (!fixed) new ResizeObserver(() => { sizeCanvas(); app.resize(canvas.width, canvas.height); }).observe(canvas);

  const frames = Number(params.get('frames') || 3);
  const timing = Number(params.get('timing') || 0);
  let drawn = 0, shown = 0, posted = false, png = null;
  function show(s) {
    const ms = (v) => (v == null ? '—' : v.toFixed(1) + ' ms');
    const p = s.passes;
    $('stats').textContent =
      `${s.adapter}\n${s.scene}: ${s.lights} point/spot + ${s.directional} directional\n${s.lists ?? ''}\n` +
      `${s.width}×${s.height}, frame ${s.frame}\nframe time ${ms(s.frame_ms)} (GPU work done to done)\n` +
      (s.timestamps ? `GPU ${ms(s.gpu_ms)}` + (p ? `\n  G-buffer ${ms(p.gbuffer)}\n  bounds ${ms(p.bounds)}\n  binning ${ms(p.binning)}\n  lighting ${ms(p.lighting)}\n  output ${ms(p.output)}` : '')
                    : 'no GPU timestamps in this browser');
    if (s.notes.length) say(s.notes.join('\n'));
  }
  function tick(now) {
    try {
      if (app.frame()) {
        drawn += 1;
        // The canvas is read in the task that drew it: its texture is still the one rendered.
        if (report && drawn === frames) png = canvas.toDataURL('image/png');
      }
      if (now - shown > 250) { show(JSON.parse(app.status())); shown = now; }
      if (report && png && drawn >= frames + timing && !posted) {
        posted = true;
        post({ status: JSON.parse(app.status()), png });
      }
    } catch (e) {
      fail(e);
      return;
    }
    requestAnimationFrame(tick);
  }
  requestAnimationFrame(tick);
}

main().catch(fail);
