// ferrobot dashboard: the 3-D view of a robot whose world has solids (the arm world), drawn with
// three.js (vendored, same origin). The server sends the bodies once (`/api/v1/world` →
// `scene3d.bodies`: name, role, shape, colour) and their poses at every frame (`poses3d`:
// [x, y, z, qx, qy, qz, qw] per body, in that order), in the world frame of REP-103 (z up).
//
// Drag to orbit, wheel to zoom, shift-drag (or right-drag) to pan. Rendering happens only when a
// frame arrives or the view moves.
import * as THREE from '/assets/vendor/three-0.170.0.module.min.js';

const ROLE_ROUGHNESS = { fixture: 0.9, link: 0.45, gripper: 0.6, object: 0.75 };

function geometryOf(shape) {
  const num = (v, d) => (typeof v === 'number' && Number.isFinite(v) && v > 0 ? v : d);
  switch (shape && shape.type) {
    case 'box': {
      const h = Array.isArray(shape.half_extents) ? shape.half_extents : [0.05, 0.05, 0.05];
      return new THREE.BoxGeometry(2 * num(h[0], 0.05), 2 * num(h[1], 0.05), 2 * num(h[2], 0.05));
    }
    case 'cylinder':
      // three's cylinders stand on y, ours on z.
      return new THREE.CylinderGeometry(num(shape.radius, 0.05), num(shape.radius, 0.05),
        2 * num(shape.half_height, 0.05), 24).rotateX(Math.PI / 2);
    case 'capsule':
      return new THREE.CapsuleGeometry(num(shape.radius, 0.05), 2 * num(shape.half_height, 0.05), 4, 12)
        .rotateX(Math.PI / 2);
    case 'sphere':
      return new THREE.SphereGeometry(num(shape.radius, 0.05), 20, 14);
    default:
      return null;
  }
}

// three's BoxGeometry takes one material per face, in this order.
const BOX_FACES = ['+x', '-x', '+y', '-y', '+z', '-z'];

// A book's spine: its title down the face, ink light or dark against the cover's colour. The
// canvas is as many pixels across the face's two sides as the face has millimetres, times 4.
function spineTexture(label, colour, across, along) {
  const canvas = document.createElement('canvas');
  canvas.width = Math.max(8, Math.round(across * 4000));
  canvas.height = Math.max(8, Math.round(along * 4000));
  const g = canvas.getContext('2d');
  g.fillStyle = `rgb(${colour[0] | 0}, ${colour[1] | 0}, ${colour[2] | 0})`;
  g.fillRect(0, 0, canvas.width, canvas.height);
  const light = colour[0] * 3 + colour[1] * 6 + colour[2] > 1280;
  g.fillStyle = light ? '#19191e' : '#f0e8c8';
  // Top to bottom, as English spines read: rotate a quarter turn clockwise about the centre.
  g.translate(canvas.width / 2, canvas.height / 2);
  g.rotate(Math.PI / 2);
  let size = canvas.width * 0.62;
  g.font = `${size}px "DejaVu Sans", sans-serif`;
  const room = canvas.height * 0.9;
  const width = g.measureText(label).width;
  if (width > room) {
    size *= room / width;
    g.font = `${size}px "DejaVu Sans", sans-serif`;
  }
  g.textAlign = 'center';
  g.textBaseline = 'middle';
  g.fillText(label, 0, 0);
  const texture = new THREE.CanvasTexture(canvas);
  texture.colorSpace = THREE.SRGBColorSpace;
  texture.anisotropy = 4;
  return texture;
}

// The face materials of a labelled book: the cover's colour, its spine face carrying the title.
function bookMaterials(b, base) {
  const h = b.shape.half_extents;
  const face = b.spine_face;
  // Across and along the spine, as three lays the face's texture out (u, v): −y spans x (the
  // thickness) and z (the height) of a standing book; −x spans z (the thickness) and y of a
  // lying one.
  const [across, along] = face === '-y' ? [2 * h[0], 2 * h[2]] : [2 * h[2], 2 * h[1]];
  if (!(across > 0 && along > 0)) return base;
  let spine;
  try {
    spine = base.clone();
    spine.map = spineTexture(String(b.label), b.colour, across, along);
    spine.color = new THREE.Color(0xffffff);
  } catch (_) {
    return base;
  }
  return BOX_FACES.map((f) => (f === face ? spine : base));
}

/// Mounts a 3-D view of `scene3d` in `container`; returns { update(poses), resize(), bodies }.
export function mount(container, scene3d) {
  const bodies = Array.isArray(scene3d && scene3d.bodies) ? scene3d.bodies : [];
  // preserveDrawingBuffer: the browser test (and a screenshot) reads the pixels back.
  const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
  const canvas = renderer.domElement;
  canvas.dataset.testid = 'view3d-canvas';
  canvas.setAttribute('role', 'img');
  canvas.setAttribute('aria-label', '3-D view of the arm world: drag to orbit, wheel to zoom, shift-drag to pan');
  container.appendChild(canvas);

  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0xeef0f3);
  scene.add(new THREE.HemisphereLight(0xffffff, 0x8a8f99, 1.6));
  const sun = new THREE.DirectionalLight(0xffffff, 1.8);
  sun.position.set(1.5, -1.0, 3.0);
  scene.add(sun);
  const grid = new THREE.GridHelper(4, 40, 0xb8bcc4, 0xd6d9de);
  grid.rotateX(Math.PI / 2); // the floor is the xy plane
  scene.add(grid);
  const axes = new THREE.AxesHelper(0.25); // x red, y green, z blue at the world origin
  scene.add(axes);

  const meshes = bodies.map((b) => {
    const geometry = geometryOf(b.shape);
    if (!geometry) return null;
    const c = Array.isArray(b.colour) ? b.colour : [200, 200, 200];
    const material = new THREE.MeshStandardMaterial({
      color: new THREE.Color(`rgb(${c[0] | 0}, ${c[1] | 0}, ${c[2] | 0})`),
      roughness: ROLE_ROUGHNESS[b.role] || 0.7,
      metalness: b.role === 'link' ? 0.25 : 0.0,
    });
    const labelled = b.shape && b.shape.type === 'box' && typeof b.label === 'string' && b.label && b.spine_face;
    const mesh = new THREE.Mesh(geometry, labelled ? bookMaterials(b, material) : material);
    mesh.name = String(b.name || '');
    mesh.userData = { role: b.role, object: b.object };
    scene.add(mesh);
    return mesh;
  });

  // The orbit, z up, about the fixtures' centre; it starts in front of them (from −y, where
  // books on a shelf show their spines), a little to the side.
  const camera = new THREE.PerspectiveCamera(45, 1, 0.01, 50);
  camera.up.set(0, 0, 1);
  const target = new THREE.Vector3(0.3, 0.2, 0.6);
  const orbit = { azimuth: -1.85, elevation: 0.42, distance: 2.4 };
  let aimed = false;
  // Once the bodies have their first poses: look at the fixtures' centre from far enough to
  // see them all.
  function aim() {
    const fixtures = new THREE.Box3();
    meshes.forEach((m, i) => {
      if (m && bodies[i].role === 'fixture') fixtures.expandByObject(m);
    });
    if (fixtures.isEmpty()) return;
    fixtures.getCenter(target);
    orbit.distance = Math.max(1.2, 1.5 * fixtures.getSize(new THREE.Vector3()).length());
  }

  function place() {
    const e = Math.max(-1.5, Math.min(1.5, orbit.elevation));
    orbit.elevation = e;
    orbit.distance = Math.max(0.3, Math.min(12, orbit.distance));
    camera.position.set(
      target.x + orbit.distance * Math.cos(e) * Math.cos(orbit.azimuth),
      target.y + orbit.distance * Math.cos(e) * Math.sin(orbit.azimuth),
      target.z + orbit.distance * Math.sin(e));
    camera.lookAt(target);
  }

  let pending = false;
  function render() {
    if (pending) return;
    pending = true;
    requestAnimationFrame(() => {
      pending = false;
      place();
      renderer.render(scene, camera);
      container.dataset.renders = String((Number(container.dataset.renders) || 0) + 1);
    });
  }

  function resize() {
    const w = Math.max(1, container.clientWidth);
    const h = Math.max(1, container.clientHeight);
    renderer.setSize(w, h, true);
    camera.aspect = w / h;
    camera.updateProjectionMatrix();
    render();
  }

  let drag = null;
  canvas.addEventListener('pointerdown', (ev) => {
    drag = { x: ev.clientX, y: ev.clientY, pan: ev.shiftKey || ev.button === 2 };
    canvas.setPointerCapture(ev.pointerId);
  });
  canvas.addEventListener('pointermove', (ev) => {
    if (!drag) return;
    const dx = ev.clientX - drag.x;
    const dy = ev.clientY - drag.y;
    drag.x = ev.clientX;
    drag.y = ev.clientY;
    if (drag.pan) {
      // Move the target in the camera's own right/up plane, as far as the view shows.
      const scale = orbit.distance / Math.max(1, container.clientHeight);
      const right = new THREE.Vector3().setFromMatrixColumn(camera.matrix, 0);
      const up = new THREE.Vector3().setFromMatrixColumn(camera.matrix, 1);
      target.addScaledVector(right, -dx * scale).addScaledVector(up, dy * scale);
    } else {
      orbit.azimuth -= dx * 0.008;
      orbit.elevation += dy * 0.008;
    }
    render();
  });
  const end = () => { drag = null; };
  canvas.addEventListener('pointerup', end);
  canvas.addEventListener('pointercancel', end);
  canvas.addEventListener('contextmenu', (ev) => ev.preventDefault());
  canvas.addEventListener('wheel', (ev) => {
    ev.preventDefault();
    orbit.distance *= Math.exp(ev.deltaY * 0.001);
    render();
  }, { passive: false });
  if (typeof ResizeObserver === 'function') new ResizeObserver(resize).observe(container);

  let frames = 0;
  /// Poses in the order of the bodies; anything malformed is skipped.
  function update(poses) {
    if (!Array.isArray(poses)) return;
    const n = Math.min(poses.length, meshes.length);
    for (let i = 0; i < n; i += 1) {
      const p = poses[i];
      const mesh = meshes[i];
      if (!mesh || !Array.isArray(p) || p.length !== 7 || !p.every(Number.isFinite)) continue;
      mesh.position.set(p[0], p[1], p[2]);
      mesh.quaternion.set(p[3], p[4], p[5], p[6]);
    }
    if (!aimed) {
      aim();
      aimed = true;
    }
    frames += 1;
    container.dataset.frames = String(frames);
    render();
  }

  /// Lights up the books whose spine title is one of `titles` (the library's hits; a title
  /// matches with or without its subtitle), and dims nothing else. Returns the bodies lit.
  function highlight(titles) {
    const key = (t) => String(t || '').split(':')[0].trim().toLowerCase();
    const wanted = new Set((Array.isArray(titles) ? titles : []).map(key).filter(Boolean));
    const lit = [];
    meshes.forEach((m, i) => {
      if (!m) return;
      const on = typeof bodies[i].label === 'string' && wanted.has(key(bodies[i].label));
      const materials = Array.isArray(m.material) ? m.material : [m.material];
      materials.forEach((mat) => { if (mat.emissive) mat.emissive.setHex(on ? 0x6a5a00 : 0x000000); });
      if (on) lit.push(m.name);
    });
    container.dataset.highlighted = lit.join('|');
    render();
    return lit;
  }

  container.dataset.bodies = String(meshes.filter(Boolean).length);
  resize();
  return { update, resize, render, highlight, bodies: meshes.length };
}
