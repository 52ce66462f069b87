// The 3-D view: the fused map's resampled points coloured by robot, each robot's trajectory as a line
// with a marker at its latest pose, orbit controls. Mission frame, z up.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';

export class MapView {
  constructor(container) {
    this.container = container;
    // preserveDrawingBuffer: the canvas can be read back (screenshots, the browser test's pixel check).
    this.renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(window.devicePixelRatio || 1);
    this.renderer.setClearColor(0x10141a);
    container.appendChild(this.renderer.domElement);
    this.scene = new THREE.Scene();
    this.camera = new THREE.PerspectiveCamera(50, 1, 0.05, 5000);
    this.camera.up.set(0, 0, 1);
    this.camera.position.set(-20, -20, 20);
    this.controls = new OrbitControls(this.camera, this.renderer.domElement);
    this.controls.addEventListener('change', () => this.render());
    this.points = null;
    this.trajectories = new THREE.Group();
    this.scene.add(this.trajectories);
    this.grid = null;
    this.fitted = false;
    this.markerRadius = 0.3;
    new ResizeObserver(() => this.resize()).observe(container);
    this.resize();
  }

  resize() {
    const w = Math.max(1, this.container.clientWidth);
    const h = Math.max(1, this.container.clientHeight);
    this.renderer.setSize(w, h, false);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    this.render();
  }

  /** Renders on the next animation frame (many changes in one frame cost one render). */
  render() {
    if (this.pending) return;
    this.pending = requestAnimationFrame(() => this.renderNow());
  }

  /** Renders at once (after new data, so the canvas shows it when the page says it is loaded). */
  renderNow() {
    if (this.pending) cancelAnimationFrame(this.pending);
    this.pending = 0;
    this.renderer.render(this.scene, this.camera);
  }

  /** Replaces the point cloud: cloud = parsePly() output; palette colours the `robot` property. */
  setPoints(cloud, palette) {
    if (this.points) {
      this.scene.remove(this.points);
      this.points.geometry.dispose();
      this.points.material.dispose();
    }
    const { count, properties: p } = cloud;
    const positions = new Float32Array(count * 3);
    const colours = new Float32Array(count * 3);
    const byRobot = p.robot ? new Map() : null;
    // Palette colours are sRGB; THREE.Color converts them into the linear working space of the renderer.
    const linear = (id) => {
      const c = new THREE.Color(palette.colour(id));
      return [c.r, c.g, c.b];
    };
    let kept = 0;
    for (let i = 0; i < count; ++i) {
      const x = p.x[i], y = p.y[i], z = p.z[i];
      if (!Number.isFinite(x) || !Number.isFinite(y) || !Number.isFinite(z)) continue;
      positions.set([x, y, z], kept * 3);
      let rgb;
      if (byRobot) {
        const id = p.robot[i];
        if (!byRobot.has(id)) byRobot.set(id, linear(id));
        rgb = byRobot.get(id);
      } else if (p.red) {
        const c = new THREE.Color().setRGB(p.red[i] / 255, p.green[i] / 255, p.blue[i] / 255, THREE.SRGBColorSpace);
        rgb = [c.r, c.g, c.b];
      } else {
        rgb = [0.8, 0.8, 0.8];
      }
      colours.set(rgb, kept * 3);
      ++kept;
    }
    const geometry = new THREE.BufferGeometry();
    geometry.setAttribute('position', new THREE.BufferAttribute(positions.subarray(0, kept * 3), 3));
    geometry.setAttribute('color', new THREE.BufferAttribute(colours.subarray(0, kept * 3), 3));
    geometry.computeBoundingBox();
    // Fixed on-screen size: the map stays legible from any distance (the cave may be 10 m or 1 km long).
    const material = new THREE.PointsMaterial({ size: 2.5 * this.renderer.getPixelRatio(), vertexColors: true, sizeAttenuation: false });
    this.points = new THREE.Points(geometry, material);
    this.scene.add(this.points);
    if (!this.fitted && kept > 0) this.fit(geometry.boundingBox);
    this.render();
    return kept;
  }

  /** Replaces the trajectories: Map(robot id -> [{x, y, z}] in time order). */
  setTrajectories(byRobot, palette) {
    for (const child of [...this.trajectories.children]) {
      this.trajectories.remove(child);
      child.geometry.dispose();
      child.material.dispose();
    }
    for (const [id, poses] of byRobot) {
      if (!poses.length) continue;
      const colour = new THREE.Color(palette.colour(id));
      const geometry = new THREE.BufferGeometry().setFromPoints(poses.map((q) => new THREE.Vector3(q.x, q.y, q.z)));
      // Drawn over the points (no depth test): the path runs inside the cave walls the points outline.
      const lineColour = colour.clone().lerp(new THREE.Color(1, 1, 1), 0.3);
      const line = new THREE.Line(geometry, new THREE.LineBasicMaterial({ color: lineColour, depthTest: false, transparent: true }));
      line.renderOrder = 1;
      line.userData.robot = id;
      this.trajectories.add(line);
      const last = poses[poses.length - 1];
      const marker = new THREE.Mesh(new THREE.SphereGeometry(this.markerRadius, 16, 12),
        new THREE.MeshBasicMaterial({ color: colour, depthTest: false, transparent: true }));
      marker.renderOrder = 2;
      marker.position.set(last.x, last.y, last.z);
      this.trajectories.add(marker);
    }
    if (!this.fitted && this.trajectories.children.length) this.fit(new THREE.Box3().setFromObject(this.trajectories));
    this.render();
  }

  /** Points the camera at a box (first data only: later refreshes keep the user's view). */
  fit(box) {
    if (box.isEmpty()) return;
    const centre = box.getCenter(new THREE.Vector3());
    const size = box.getSize(new THREE.Vector3());
    const radius = Math.max(size.length() / 2, 1);
    const distance = radius / Math.sin((this.camera.fov * Math.PI) / 360);
    this.markerRadius = Math.max(0.15, radius / 80);
    this.camera.position.copy(centre).add(new THREE.Vector3(-0.35, -0.75, 0.55).normalize().multiplyScalar(distance * 0.85));
    this.camera.near = Math.max(0.01, distance / 1000);
    this.camera.far = distance * 10;
    this.camera.updateProjectionMatrix();
    this.controls.target.copy(centre);
    this.controls.update();
    if (this.grid) this.scene.remove(this.grid);
    const extent = Math.ceil(Math.max(size.x, size.y, 2) * 1.2);
    this.grid = new THREE.GridHelper(extent, Math.min(100, extent), 0x2c3440, 0x1e252e);
    this.grid.rotation.x = Math.PI / 2;  // GridHelper lies in x-z; the mission frame is z up
    this.grid.position.set(centre.x, centre.y, box.min.z);
    this.scene.add(this.grid);
    this.fitted = true;
  }
}
