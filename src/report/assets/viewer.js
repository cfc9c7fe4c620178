// quadnav's 3D flight viewer (report pages). Needs the global THREE of three-0.187.0.min.js.
// Each div.qn-viewer holds its data in a script element of type application/json: the scene
// (obstacles, planned path, start, goal, bounds) and every flight sampled every `dt` seconds
// (positions at full precision, attitude, reference point, eta_min, h, speed, contacts).
// Between samples the pose is interpolated linearly (positions) and by nlerp (attitude).
// The state is exposed as window.quadnavViewer for tests and scripts:
//   quadnavViewer.viewers[i].setTime(t); quadnavViewer.viewers[i].state('vrf').position
// A URL hash `#t=5` moves every viewer's time slider to 5 s once the page has loaded.
(function () {
  'use strict';
  var errors = [];
  var origError = console.error;
  console.error = function () {
    errors.push(Array.prototype.map.call(arguments, String).join(' '));
    origError.apply(console, arguments);
  };
  window.addEventListener('error', function (e) { errors.push(String(e.message)); });

  function rgb(c) { return new THREE.Color(c[0] / 255, c[1] / 255, c[2] / 255); }

  function Viewer(root) {
    var data = JSON.parse(root.querySelector('script.qn-data').textContent);
    var canvas = root.querySelector('canvas');
    var self = this;
    this.root = root;
    this.data = data;
    this.scene = data.scene;
    this.time = 0;
    this.playing = false;
    this.speed = 1;
    var T = data.duration;

    var renderer = new THREE.WebGLRenderer({ canvas: canvas, antialias: true, preserveDrawingBuffer: true });
    renderer.setPixelRatio(window.devicePixelRatio || 1);
    this.renderer = renderer;
    var scene = new THREE.Scene();
    this.sceneObj = scene;
    scene.background = new THREE.Color(0xf7f7f7);
    scene.add(new THREE.HemisphereLight(0xffffff, 0x8a8a8a, 2.2));
    var sun = new THREE.DirectionalLight(0xffffff, 1.6);
    sun.position.set(0.4, -0.6, 1.0);
    scene.add(sun);

    var lo = data.bounds.min, hi = data.bounds.max;
    var center = new THREE.Vector3((lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, (lo[2] + hi[2]) / 2);
    var span = Math.max(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2], 1);
    var camera = new THREE.PerspectiveCamera(45, 1, span / 1000, span * 20);
    camera.up.set(0, 0, 1);
    this.camera = camera;
    var controls = new THREE.OrbitControls(camera, canvas);
    this.controls = controls;
    function home() {
      controls.target.copy(center);
      camera.position.set(center.x - 0.55 * span, center.y - 1.05 * span, center.z + 0.85 * span);
      controls.update();
    }
    home();

    // The ground grid, 1 m cells over the bounds.
    var gx = Math.ceil(Math.max(hi[0] - lo[0], hi[1] - lo[1]));
    var grid = new THREE.GridHelper(gx, gx, 0xbbbbbb, 0xdddddd);
    grid.rotation.x = Math.PI / 2;
    grid.position.set(center.x, center.y, 0);
    scene.add(grid);

    function line(points, color, width, opacity) {
      var g = new THREE.BufferGeometry();
      g.setAttribute('position', new THREE.Float32BufferAttribute(points, 3));
      var m = new THREE.LineBasicMaterial({ color: color, linewidth: width, transparent: opacity < 1, opacity: opacity });
      return new THREE.Line(g, m);
    }
    function flat(pts) { var a = []; pts.forEach(function (p) { a.push(p[0], p[1], p[2]); }); return a; }

    // Obstacles to scale: known grey, unknown magenta; moving ones carry their track.
    this.movers = [];
    data.obstacles.forEach(function (ob) {
      var g = new THREE.Group();
      var color = ob.known ? 0x8c8c96 : 0xbe3caa;
      var mat = new THREE.MeshLambertMaterial({ color: color, transparent: true, opacity: ob.known ? 0.55 : 0.7 });
      var edge = new THREE.LineBasicMaterial({ color: ob.moving ? 0xe07000 : (ob.known ? 0x505050 : 0x7a1a6a) });
      ob.parts.forEach(function (p) {
        var geo;
        if (p.kind === 'box') { geo = new THREE.BoxGeometry(p.size[0], p.size[1], p.size[2]); }
        else if (p.kind === 'sphere') { geo = new THREE.SphereGeometry(p.radius, 24, 16); }
        else if (p.kind === 'mesh') {
          // Triangles in world coordinates at rest.
          geo = new THREE.BufferGeometry();
          geo.setAttribute('position', new THREE.Float32BufferAttribute(flat(p.vertices), 3));
          geo.setIndex(flat(p.triangles));
          geo.computeVertexNormals();
        }
        else { geo = new THREE.CylinderGeometry(p.radius, p.radius, p.height, 28); }
        var mesh = new THREE.Mesh(geo, mat);
        var edges = new THREE.LineSegments(new THREE.EdgesGeometry(geo, 25), edge);
        [mesh, edges].forEach(function (o) {
          if (p.center) { o.position.set(p.center[0], p.center[1], p.center[2]); }
          if (p.kind === 'box') { o.rotation.z = p.yaw; }
          if (p.kind === 'cylinder') { o.rotation.x = Math.PI / 2; }
          g.add(o);
        });
      });
      scene.add(g);
      if (ob.moving) {
        self.movers.push({ group: g, track: flat(ob.track) });
        var tr = [];
        ob.track.forEach(function (d) { tr.push(ob.rest[0] + d[0], ob.rest[1] + d[1], ob.rest[2] + d[2]); });
        scene.add(line(tr, 0xe07000, 1, 0.8));
      }
    });

    // The planned path, start and goal.
    scene.add(line(flat(data.path), 0x000000, 2, 1));
    function ball(p, r, color, opacity) {
      var m = new THREE.Mesh(new THREE.SphereGeometry(r, 16, 12),
        new THREE.MeshLambertMaterial({ color: color, transparent: opacity < 1, opacity: opacity }));
      m.position.set(p[0], p[1], p[2]);
      scene.add(m);
      return m;
    }
    ball(data.start, 0.06, 0x009600, 1);
    ball(data.goal, 0.09, 0xc80000, 0.6);

    // Flights: the whole path faint, the trail up to the cursor, the body, the reference point
    // and the contacts.
    this.flights = {};
    data.flights.forEach(function (f) {
      var n = f.t.length;
      var c = rgb(f.color);
      var all = line(f.pos, c, 1, 0.25);
      var trail = line(f.pos, c, 2, 1);
      var body = new THREE.Mesh(new THREE.BoxGeometry(data.body[0], data.body[1], data.body[2]),
        new THREE.MeshLambertMaterial({ color: c }));
      var ref = new THREE.Mesh(new THREE.SphereGeometry(0.035, 12, 8), new THREE.MeshBasicMaterial({ color: 0x000000 }));
      var group = new THREE.Group();
      [all, trail, body, ref].forEach(function (o) { group.add(o); });
      f.contacts.forEach(function (k) {
        var m = new THREE.Mesh(new THREE.SphereGeometry(0.06, 16, 12), new THREE.MeshBasicMaterial({ color: 0xdc0000 }));
        m.position.set(k.position[0], k.position[1], k.position[2]);
        group.add(m);
      });
      scene.add(group);
      self.flights[f.name] = { data: f, n: n, group: group, trail: trail, body: body, ref: ref, visible: true, now: null };
    });

    // Controls: slider, play and pause, speed, one checkbox per flight.
    var slider = root.querySelector('input.qn-time');
    var clock = root.querySelector('.qn-clock');
    var play = root.querySelector('button.qn-play');
    var speed = root.querySelector('select.qn-speed');
    var values = root.querySelector('tbody.qn-values');
    slider.max = String(T);
    slider.step = String(data.dt);
    this.slider = slider;
    slider.addEventListener('input', function () { self.setTime(parseFloat(slider.value)); });
    speed.addEventListener('change', function () { self.speed = parseFloat(speed.value); });
    play.addEventListener('click', function () { self.toggle(); });
    root.querySelector('button.qn-home').addEventListener('click', function () { home(); self.render(); });
    root.querySelectorAll('input.qn-flight').forEach(function (box) {
      box.addEventListener('change', function () {
        var f = self.flights[box.getAttribute('data-flight')];
        f.visible = box.checked;
        f.group.visible = box.checked;
        self.render();
      });
    });
    controls.addEventListener('change', function () { self.render(); });

    this.play = play;
    this.values = values;
    this.clock = clock;
    this.duration = T;
    var last = null;
    function frame(now) {
      if (!self.playing) { last = null; return; }
      if (last !== null) {
        var t = self.time + (now - last) / 1000 * self.speed;
        if (t >= T) { t = T; self.toggle(); }
        self.setTime(t);
      }
      last = now;
      requestAnimationFrame(frame);
    }
    this.frame = frame;
    function resize() {
      var w = canvas.clientWidth || 800, h = canvas.clientHeight || 480;
      renderer.setSize(w, h, false);
      camera.aspect = w / h;
      camera.updateProjectionMatrix();
      self.render();
    }
    window.addEventListener('resize', resize);
    this.resize = resize;
    this.setTime(0);
    resize();
  }

  Viewer.prototype.toggle = function () {
    this.playing = !this.playing;
    this.play.textContent = this.playing ? '❚❚ pause' : '▶ play';
    if (this.playing) {
      if (this.time >= this.duration) { this.setTime(0); }
      requestAnimationFrame(this.frame);
    }
  };

  // Sample index and fraction of time t in a flight sampled at times ts.
  function locate(ts, t) {
    var n = ts.length;
    if (t <= ts[0]) { return [0, 0]; }
    if (t >= ts[n - 1]) { return [n - 1, 0]; }
    var lo = 0, hi = n - 1;
    while (hi - lo > 1) { var mid = (lo + hi) >> 1; if (ts[mid] <= t) { lo = mid; } else { hi = mid; } }
    return [lo, (t - ts[lo]) / (ts[hi] - ts[lo])];
  }
  function lerp3(a, i, u) {
    var j = u > 0 ? i + 1 : i;
    return [0, 1, 2].map(function (k) { return u > 0 ? a[3 * i + k] + u * (a[3 * j + k] - a[3 * i + k]) : a[3 * i + k]; });
  }
  function lerp1(a, i, u) {
    var x = a[i];
    if (u > 0 && a[i + 1] !== null && x !== null) { x = x + u * (a[i + 1] - x); }
    return x;
  }

  Viewer.prototype.setTime = function (t) {
    var self = this;
    t = Math.max(0, Math.min(this.duration, t));
    this.time = t;
    if (parseFloat(this.slider.value) !== t) { this.slider.value = String(t); }
    this.clock.textContent = 't = ' + t.toFixed(2) + ' s';
    this.movers.forEach(function (m) {
      var ts = self.data.obstacle_t;
      var at = locate(ts, t);
      var d = lerp3(m.track, at[0], at[1]);
      m.group.position.set(d[0], d[1], d[2]);
    });
    var rows = [];
    Object.keys(this.flights).forEach(function (name) {
      var f = self.flights[name], d = f.data;
      var at = locate(d.t, t), i = at[0], u = at[1];
      var p = lerp3(d.pos, i, u);
      var q0 = d.quat.slice(4 * i, 4 * i + 4);
      var q = new THREE.Quaternion(q0[0], q0[1], q0[2], q0[3]);
      if (u > 0) {
        var q1 = d.quat.slice(4 * i + 4, 4 * i + 8);
        q.slerp(new THREE.Quaternion(q1[0], q1[1], q1[2], q1[3]), u);
      }
      f.body.position.set(p[0], p[1], p[2]);
      f.body.quaternion.copy(q);
      var r = lerp3(d.ref, i, u);
      f.ref.position.set(r[0], r[1], r[2]);
      f.trail.geometry.setDrawRange(0, i + 1);
      var done = t > d.t[d.t.length - 1];
      f.now = {
        t: t,
        position: [f.body.position.x, f.body.position.y, f.body.position.z],
        eta_min: lerp1(d.eta, i, u),
        cbf_h: lerp1(d.h, i, u),
        speed: lerp1(d.speed, i, u),
        ended: done
      };
      var fmt = function (x, p) { return x === null ? '–' : x.toFixed(p); };
      var bad = f.now.eta_min !== null && f.now.eta_min <= 0 ? ' class="qn-bad"' : '';
      rows.push('<tr><td class="l"><span class="swatch" style="background:rgb(' + d.color.join(',') + ')"></span>' +
        name + '</td><td' + bad + '>' + fmt(f.now.eta_min, 3) + '</td><td>' + fmt(f.now.cbf_h, 3) +
        '</td><td>' + fmt(f.now.speed, 2) + '</td><td>' + fmt(p[2], 2) + '</td></tr>');
    });
    this.values.innerHTML = rows.join('');
    this.render();
    this.root.setAttribute('data-time', String(t));
  };

  Viewer.prototype.render = function () { this.renderer.render(this.sceneObj, this.camera); };

  // The vehicle's state of flight `name` at the cursor time.
  Viewer.prototype.state = function (name) { return this.flights[name] ? this.flights[name].now : null; };

  // Pixels of the canvas that differ from the background.
  Viewer.prototype.nonBlankPixels = function () {
    var gl = this.renderer.getContext();
    this.render();
    var w = gl.drawingBufferWidth, h = gl.drawingBufferHeight;
    var px = new Uint8Array(w * h * 4);
    gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, px);
    var n = 0;
    for (var k = 0; k < px.length; k += 4) {
      if (Math.abs(px[k] - 247) + Math.abs(px[k + 1] - 247) + Math.abs(px[k + 2] - 247) > 24) { n++; }
    }
    return n;
  };

  var viewers = [];
  window.quadnavViewer = { viewers: viewers, errors: errors, get: function (scene) {
    return viewers.filter(function (v) { return v.scene === scene; })[0] || null;
  } };

  function start() {
    document.querySelectorAll('div.qn-viewer').forEach(function (root) {
      try {
        var v = new Viewer(root);
        viewers.push(v);
      } catch (e) {
        errors.push('viewer ' + root.id + ': ' + e);
        root.querySelector('.qn-note').textContent = 'The 3D viewer could not start here (' + e + ').';
      }
    });
    var m = /(?:^|[#&])t=([0-9.]+)/.exec(window.location.hash);
    viewers.forEach(function (v) {
      if (m) {
        v.slider.value = m[1];
        v.slider.dispatchEvent(new Event('input'));
      }
      var s = { scene: v.scene, t: v.time, nonblank: v.nonBlankPixels(), flights: {} };
      Object.keys(v.flights).forEach(function (k) { s.flights[k] = v.state(k); });
      v.root.setAttribute('data-state', JSON.stringify(s));
    });
    document.body.setAttribute('data-viewers', String(viewers.length));
    document.body.setAttribute('data-console-errors', String(errors.length));
    if (errors.length) { document.body.setAttribute('data-console-error-text', errors.join(' | ').slice(0, 500)); }
  }
  if (document.readyState === 'loading') { document.addEventListener('DOMContentLoaded', start); } else { start(); }
})();
