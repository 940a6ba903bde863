// Software rasterizer. Shapes are tessellated into triangles, lit per vertex (ambient, a key
// light, a weak headlight), clipped at the near plane and rasterized with perspective-correct
// interpolation into a small G-buffer (depth, base colour, light terms). A second, orthographic
// pass from the key light gives a shadow map that the resolve step applies per pixel.

#include "narrate/sim/render.hpp"

#include <opencv2/aruco.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>

#include "narrate/core/error.hpp"
#include "narrate/core/parallel.hpp"

namespace narrate::sim {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr int kCylinderSegments = 28;
constexpr int kSphereStacks = 12;
constexpr int kSphereSlices = 24;
constexpr int kShadowSize = 1024;
// Marker layout on a cube face, in face units: a band of the cube's colour, a light quiet zone,
// then the 6 x 6 marker (border included) over the middle 70 %.
constexpr double kBand = 0.05;
constexpr double kMarkerMargin = 0.17;

struct Vertex {
  Vec3 p;
  Vec3 n;
  double u = 0.0, v = 0.0;
};

struct Triangle {
  std::array<Vertex, 3> v;
  int surface = 0;  // index into the surfaces table
  bool two_sided = false;
  bool casts_shadow = true;
};

// How a triangle's pixels get their base colour.
struct Surface {
  Vec3 colour;
  int marker = -1;  // index into the marker table
  Vec3 tint;        // marker's white cells and quiet zone
};

Vec3 rgb(const Rgba& c) { return Vec3(c.r, c.g, c.b); }

// ---- tessellation (local frame, counter-clockwise seen from outside) -------------------------

void add_quad(std::vector<Triangle>& out, const Vertex& a, const Vertex& b, const Vertex& c,
              const Vertex& d, int surface) {
  out.push_back({{a, b, c}, surface});
  out.push_back({{a, c, d}, surface});
}

void box(std::vector<Triangle>& out, const Vec3& size, int surface) {
  const Vec3 h = size / 2.0;
  for (int axis = 0; axis < 3; ++axis) {
    for (int sign : {1, -1}) {
      Vec3 n = Vec3::Zero();
      n[axis] = sign;
      // "Up" on the face: +z for the sides, +y for top and bottom; right = up x n.
      Vec3 t = axis == 2 ? Vec3(0, 1, 0) : Vec3(0, 0, 1);
      const Vec3 r = t.cross(n);
      const double hr = std::abs(r.dot(h)), ht = std::abs(t.dot(h)), hn = std::abs(n.dot(h));
      auto corner = [&](double sr, double st) {
        Vertex v;
        v.p = n * hn + r * (sr * hr) + t * (st * ht);
        v.n = n;
        v.u = 0.5 + 0.5 * sr;
        v.v = 0.5 - 0.5 * st;
        return v;
      };
      add_quad(out, corner(-1, -1), corner(1, -1), corner(1, 1), corner(-1, 1), surface);
    }
  }
}

void cylinder(std::vector<Triangle>& out, double r, double length, int surface) {
  const double h = length / 2.0;
  for (int i = 0; i < kCylinderSegments; ++i) {
    const double a0 = 2 * kPi * i / kCylinderSegments, a1 = 2 * kPi * (i + 1) / kCylinderSegments;
    const Vec3 d0(std::cos(a0), std::sin(a0), 0), d1(std::cos(a1), std::sin(a1), 0);
    auto side = [&](const Vec3& d, double z) {
      Vertex v;
      v.p = r * d + Vec3(0, 0, z);
      v.n = d;
      return v;
    };
    add_quad(out, side(d0, -h), side(d1, -h), side(d1, h), side(d0, h), surface);
    for (int s : {1, -1}) {
      Vertex c, p0, p1;
      c.p = Vec3(0, 0, s * h);
      p0.p = r * d0 + c.p;
      p1.p = r * d1 + c.p;
      c.n = p0.n = p1.n = Vec3(0, 0, s);
      if (s > 0)
        out.push_back({{c, p0, p1}, surface});
      else
        out.push_back({{c, p1, p0}, surface});
    }
  }
}

void sphere(std::vector<Triangle>& out, double r, int surface) {
  auto at = [&](int i, int j) {
    const double th = kPi * i / kSphereStacks, ph = 2 * kPi * j / kSphereSlices;
    Vertex v;
    v.n = Vec3(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th));
    v.p = r * v.n;
    return v;
  };
  for (int i = 0; i < kSphereStacks; ++i)
    for (int j = 0; j < kSphereSlices; ++j)
      add_quad(out, at(i + 1, j), at(i + 1, j + 1), at(i, j + 1), at(i, j), surface);
}

void mesh(std::vector<Triangle>& out, const Shape& s, int surface) {
  if (!s.mesh) return;
  for (const auto& t : s.mesh->triangles) {
    Triangle tri;
    for (int k = 0; k < 3; ++k) tri.v[k].p = s.mesh->vertices[t[k]].cwiseProduct(s.scale);
    Vec3 n = (tri.v[1].p - tri.v[0].p).cross(tri.v[2].p - tri.v[0].p);
    n = n.norm() > 0 ? n.normalized() : Vec3::UnitZ();
    for (auto& v : tri.v) v.n = n;
    tri.surface = surface;
    tri.two_sided = true;  // an STL's winding is not to be trusted
    out.push_back(tri);
  }
}

// ---- rasterization ---------------------------------------------------------------------------

struct ScreenVertex {
  double x, y;  // pixels
  double iz;    // 1 / depth (perspective) or depth (orthographic)
  const Vertex* src;
  Vec3 cam;  // camera-frame position (perspective) for attributes
};

double edge(const ScreenVertex& a, const ScreenVertex& b, double px, double py) {
  return (b.x - a.x) * (py - a.y) - (b.y - a.y) * (px - a.x);
}

// std::floor as an int for |f| well inside int's range, without a library call.
int floor_int(double f) {
  const int i = static_cast<int>(f);
  return f < i ? i - 1 : i;
}

// Narrows the pixels [xa, xb] of a row to those where an edge function, w at pixel x0 and
// stepping by s a pixel, is not below 0 by much: two pixels of margin, far above what rounding
// of the stepped sums can reach. An edge nearly along the row (|w| >= 1e7 |s|) narrows nothing.
void narrow_to_edge(double w, double s, int x0, int& xa, int& xb) {
  if (!(std::abs(w) < 1e7 * std::abs(s))) return;
  const double zero = x0 - w / s;  // where the edge function is 0
  if (s > 0)
    xa = std::max(xa, floor_int(zero) - 2);
  else
    xb = std::min(xb, floor_int(zero) + 3);
}

// True when no pixel in [xa, xb] of a depth row is farther than `nearest`.
bool row_hidden(const float* row, int xa, int xb, double nearest) {
  for (int x = xa; x <= xb; ++x)
    if (!(row[x] <= nearest)) return false;
  return true;
}

// One row of a triangle being rasterized: its edge functions at the current pixel, its depth row,
// the last pixel it may cover and whether it is drawn at all.
struct RowWalk {
  std::array<double, 3> w{};
  const float* depth = nullptr;
  int end = 0;
  bool drawn = false;
};

// A lower bound of the depths a triangle's pixels get: its vertices' least depth, less a margin
// far above the rounding of interpolation (relative 1e-5 of the largest magnitude).
double nearest_depth(double z0, double z1, double z2) {
  const double largest = std::max({std::abs(z0), std::abs(z1), std::abs(z2)});
  return std::min({z0, z1, z2}) - 1e-5 * largest;
}

// The rows [begin, end) of a target that a rasterization draws.
struct RowBand {
  int begin = 0;
  int end = 0;
};

// Calls `pixel(x, y, w0, w1, w2)` with normalized barycentrics for every pixel centre covered
// where the target's `depth` buffer (`width` a row) is farther than `nearest`, the triangle's
// least depth: where it is not, the pixel would fail its depth test anyway.
template <typename F>
void rasterize(const ScreenVertex& a, const ScreenVertex& b0, const ScreenVertex& c0, int width,
               RowBand rows, const std::vector<float>& depth, double nearest, F&& pixel) {
  const ScreenVertex* pb = &b0;
  const ScreenVertex* pc = &c0;
  double area = edge(a, *pb, pc->x, pc->y);
  if (area == 0.0 || !std::isfinite(area)) return;
  if (area < 0) {
    std::swap(pb, pc);
    area = -area;
  }
  const ScreenVertex& b = *pb;
  const ScreenVertex& c = *pc;
  const int x0 = std::max(0, static_cast<int>(std::ceil(std::min({a.x, b.x, c.x}))));
  const int x1 = std::min(width - 1, static_cast<int>(std::floor(std::max({a.x, b.x, c.x}))));
  const int y0 = std::max(rows.begin, static_cast<int>(std::ceil(std::min({a.y, b.y, c.y}))));
  const int y1 = std::min(rows.end - 1, static_cast<int>(std::floor(std::max({a.y, b.y, c.y}))));
  if (x0 > x1 || y0 > y1) return;
  const double inv = 1.0 / area;
  // Edge functions are affine in x: step them along each row.
  const double ax = -(c.y - b.y), bx = -(a.y - c.y), cx = -(b.y - a.y);
  const bool swapped = pb != &b0;
  // Rows are walked kRowBatch at a time: the steps before any of them may be covered are taken
  // together, as independent sums run side by side (one row's are a chain of dependent adds).
  constexpr int kRowBatch = 4;
  for (int yb = y0; yb <= y1; yb += kRowBatch) {
    std::array<RowWalk, kRowBatch> rows{};
    int lead = x1 - x0 + 1;  // steps every drawn row of the batch takes before its run
    bool any = false;
    for (int i = 0; i < kRowBatch && yb + i <= y1; ++i) {
      RowWalk& r = rows[i];
      const int y = yb + i;
      r.w = {edge(b, c, x0, y), edge(c, a, x0, y), edge(a, b, x0, y)};
      // A row whose pixels near the triangle all hold a nearer surface is passed over: none of
      // them would be drawn.
      int xa = x0, xb = x1;
      narrow_to_edge(r.w[0], ax, x0, xa, xb);
      narrow_to_edge(r.w[1], bx, x0, xa, xb);
      narrow_to_edge(r.w[2], cx, x0, xa, xb);
      r.depth = &depth[static_cast<std::size_t>(y) * width];
      r.drawn = xa <= xb && !row_hidden(r.depth, xa, xb, nearest);
      r.end = xb;
      if (!r.drawn) continue;
      any = true;
      lead = std::min(lead, std::max(0, xa - x0));
    }
    if (!any) continue;
    for (int k = 0; k < lead; ++k)
      for (RowWalk& r : rows) {
        r.w[0] += ax;
        r.w[1] += bx;
        r.w[2] += cx;
      }
    for (int i = 0; i < kRowBatch && yb + i <= y1; ++i) {
      RowWalk& r = rows[i];
      if (!r.drawn) continue;
      const int y = yb + i;
      double w0 = r.w[0], w1 = r.w[1], w2 = r.w[2];
      // Each w only grows or only shrinks along the row (adding a constant rounds
      // monotonically), so the covered pixels are one run: the row ends where the run does.
      bool in_run = false;
      for (int x = x0 + lead; x <= r.end; ++x, w0 += ax, w1 += bx, w2 += cx) {
        if (w0 < 0 || w1 < 0 || w2 < 0) {
          if (in_run) break;
          continue;
        }
        in_run = true;
        if (r.depth[x] <= nearest) continue;  // a nearer surface is drawn there
        // Barycentrics in the caller's vertex order (a, b0, c0).
        const double l0 = w0 * inv, l1 = w1 * inv, l2 = w2 * inv;
        if (swapped)
          pixel(x, y, l0, l2, l1);
        else
          pixel(x, y, l0, l1, l2);
      }
    }
  }
}

// Clips a camera-space triangle against z >= near; returns 0, 3 or 4 vertices.
int clip_near(const std::array<Vertex, 3>& cam, double near, std::array<Vertex, 4>& out) {
  int n = 0;
  for (int i = 0; i < 3; ++i) {
    const Vertex& p = cam[i];
    const Vertex& q = cam[(i + 1) % 3];
    const bool pin = p.p.z() >= near, qin = q.p.z() >= near;
    if (pin) out[n++] = p;
    if (pin != qin) {
      const double t = (near - p.p.z()) / (q.p.z() - p.p.z());
      Vertex m;
      m.p = p.p + t * (q.p - p.p);
      m.n = (p.n + t * (q.n - p.n));
      m.u = p.u + t * (q.u - p.u);
      m.v = p.v + t * (q.v - p.v);
      out[n++] = m;
    }
  }
  return n;
}

using Col = Eigen::Vector3f;

// Per-pixel inputs of the resolve step. Kept between frames: no allocation per frame.
struct GBuffer {
  int width = 0, height = 0;
  std::vector<float> depth;    // camera z, +inf where empty
  std::vector<Col> colour;     // base colour
  std::vector<float> ambient;  // light that shadows do not take away
  std::vector<float> diffuse;  // key light
  // When not empty, the pixels drawn and resolved (1): reset() puts the others at depth 0, in
  // front of everything, so the rasterizer passes over them as over a nearer surface
  // (supersampling only where a pixel's neighbourhood is not flat). Its owner sets it; reset()
  // keeps it.
  std::vector<std::uint8_t> only;
  void reset(int w, int h) {
    width = w;
    height = h;
    const std::size_t n = static_cast<std::size_t>(w) * h;
    depth.resize(n);
    const float empty = std::numeric_limits<float>::infinity();
    if (only.size() == n)
      for (std::size_t i = 0; i < n; ++i) depth[i] = only[i] ? empty : 0.0f;
    else
      std::fill(depth.begin(), depth.end(), empty);
    colour.resize(n);
    ambient.resize(n);
    diffuse.resize(n);
  }
};

// Orthographic depth map seen from the key light.
struct ShadowMap {
  Eigen::Matrix3d to_light;  // rows: light x, y, z (z along the light's travel)
  double x0 = 0, y0 = 0, scale = 1;
  std::vector<float> depth;
  // Depth bias for a surface at `cosine` to the light: grazing surfaces need more.
  double bias(double cosine) const {
    const double c = std::clamp(cosine, 0.05, 1.0);
    return 0.002 + std::min(0.02, 1.5 / scale * std::sqrt(1 - c * c) / c);
  }
  // Fraction of light reaching light-space point (lx, ly, lz) (3 x 3 percentage-closer filter)
  // with the depth bias `bias` (bias(), which the caller keeps while the cosine repeats).
  double light(double lx, double ly, double lz, double bias) const {
    const double fx = (lx - x0) * scale, fy = (ly - y0) * scale;
    // Beyond a texel outside the map every sample is outside, so lit (NaN included).
    if (!(fx >= -1.0 && fx < kShadowSize + 1.0 && fy >= -1.0 && fy < kShadowSize + 1.0)) return 1.0;
    const int ix = floor_int(fx), iy = floor_int(fy);
    const float* d = depth.data();
    // Inside the map the samples need no bounds test (most pixels).
    const bool inside = ix >= 1 && iy >= 1 && ix < kShadowSize - 1 && iy < kShadowSize - 1;
    auto sample = [&](int x, int y) {
      if (!inside && (x < 0 || y < 0 || x >= kShadowSize || y >= kShadowSize)) return true;
      return lz <= d[static_cast<std::size_t>(y) * kShadowSize + x] + bias;
    };
    // Four corners first: away from shadow edges they agree and the answer is 0 or 1.
    const int corners = sample(ix - 1, iy - 1) + sample(ix + 1, iy - 1) + sample(ix - 1, iy + 1) +
                        sample(ix + 1, iy + 1);
    if (corners == 0 || corners == 4) return corners / 4.0;
    const int edges = sample(ix, iy - 1) + sample(ix - 1, iy) + sample(ix + 1, iy) +
                      sample(ix, iy + 1) + sample(ix, iy);
    return (corners + edges) / 9.0;
  }
};

}  // namespace

// What one camera's drawing writes: its G-buffer and its resolved colours at its resolution, and
// the same `supersample` times finer where the image has edges.
struct View {
  GBuffer g;
  std::vector<Col> out;
  GBuffer fine;
  std::vector<Col> fine_out;
  std::vector<std::uint8_t> edges;  // per pixel at the camera's resolution: at an edge
};

struct Renderer::Impl {
  RenderOptions options;
  // Scratch reused from frame to frame (large buffers would otherwise fault in every frame).
  std::vector<Triangle> tris;
  std::vector<Surface> surfaces;
  ShadowMap shadow;
  View view;                // the calling thread's view
  std::vector<View> extra;  // further views drawn in parallel by render_views
  std::vector<std::vector<std::uint8_t>> markers;  // bits per marker id used, loaded lazily
  std::vector<int> marker_ids;

  int marker_index(int id) {
    for (std::size_t i = 0; i < marker_ids.size(); ++i)
      if (marker_ids[i] == id) return static_cast<int>(i);
    marker_ids.push_back(id);
    markers.push_back(aruco_marker_bits(id));
    return static_cast<int>(markers.size()) - 1;
  }

  // Every shape as world-frame triangles.
  void tessellate(const std::vector<VisualShape>& shapes, std::vector<Triangle>& tris,
                  std::vector<Surface>& surfaces) {
    for (const auto& s : shapes) {
      Surface surf;
      surf.colour = rgb(s.appearance.colour);
      if (s.appearance.marker_id >= 0 && s.shape.kind == ShapeKind::Box) {
        surf.marker = marker_index(s.appearance.marker_id);
        surf.tint = 0.45 * surf.colour + 0.55 * Vec3::Ones();
      }
      const int index = static_cast<int>(surfaces.size());
      surfaces.push_back(surf);
      const std::size_t first = tris.size();
      switch (s.shape.kind) {
        case ShapeKind::Box:
          box(tris, s.shape.size, index);
          break;
        case ShapeKind::Cylinder:
          cylinder(tris, s.shape.radius, s.shape.length, index);
          break;
        case ShapeKind::Sphere:
          sphere(tris, s.shape.radius, index);
          break;
        case ShapeKind::Mesh:
          mesh(tris, s.shape, index);
          break;
      }
      const Iso3 t = s.pose.isometry();
      const Eigen::Matrix3d R = t.linear();
      // Only what stands above the table top casts shadows (robots, objects, the stove): the
      // table and the floor are receivers, and leaving them out keeps the map tight and sharp.
      double top = -1e9;
      for (std::size_t i = first; i < tris.size(); ++i) {
        for (auto& v : tris[i].v) {
          v.p = t * v.p;
          v.n = R * v.n;
          top = std::max(top, v.p.z());
        }
      }
      for (std::size_t i = first; i < tris.size(); ++i) tris[i].casts_shadow = top > 1e-3;
    }
  }

  void shadow_map() {
    ShadowMap& m = shadow;
    const Vec3 lz = -options.light_direction.normalized();
    Vec3 lx = lz.cross(Vec3::UnitZ());
    if (lx.norm() < 1e-6) lx = Vec3::UnitX();
    lx.normalize();
    const Vec3 ly = lz.cross(lx);
    m.to_light.row(0) = lx;
    m.to_light.row(1) = ly;
    m.to_light.row(2) = lz;
    double xmin = 1e9, xmax = -1e9, ymin = 1e9, ymax = -1e9;
    for (const auto& t : tris) {
      if (!t.casts_shadow) continue;
      for (const auto& v : t.v) {
        const Vec3 l = m.to_light * v.p;
        xmin = std::min(xmin, l.x());
        xmax = std::max(xmax, l.x());
        ymin = std::min(ymin, l.y());
        ymax = std::max(ymax, l.y());
      }
    }
    m.depth.assign(static_cast<std::size_t>(kShadowSize) * kShadowSize,
                   std::numeric_limits<float>::infinity());
    if (xmin > xmax) return;
    m.x0 = xmin;
    m.y0 = ymin;
    m.scale = (kShadowSize - 1) / std::max(xmax - xmin, ymax - ymin);
    // Two bands of rows drawn at once: each pixel's depth is the least of its triangles', in any
    // order.
    for_each_on_threads(2, [&](std::size_t i) {
      shadow_rows(
          {static_cast<int>(i) * kShadowSize / 2, static_cast<int>(i + 1) * kShadowSize / 2});
    });
  }

  // The shadow map's rows `band` from the prepared triangles.
  void shadow_rows(RowBand band) {
    ShadowMap& m = shadow;
    for (const auto& t : tris) {
      if (!t.casts_shadow) continue;
      std::array<ScreenVertex, 3> sv;
      for (int k = 0; k < 3; ++k) {
        const Vec3 l = m.to_light * t.v[k].p;
        sv[k] = {(l.x() - m.x0) * m.scale, (l.y() - m.y0) * m.scale, l.z(), &t.v[k], l};
      }
      // Faces turned away from the light hide behind the lit ones of the same closed shape.
      if (!t.two_sided &&
          (t.v[1].p - t.v[0].p).cross(t.v[2].p - t.v[0].p).dot(m.to_light.row(2)) > 0)
        continue;
      rasterize(sv[0], sv[1], sv[2], kShadowSize, band, m.depth,
                nearest_depth(sv[0].iz, sv[1].iz, sv[2].iz),
                [&](int x, int y, double b0, double b1, double b2) {
                  const float z = static_cast<float>(b0 * sv[0].iz + b1 * sv[1].iz + b2 * sv[2].iz);
                  float& d = m.depth[static_cast<std::size_t>(y) * kShadowSize + x];
                  d = std::min(d, z);
                });
    }
  }

  Vec3 surface_colour(const Surface& s, double u, double v) const {
    if (s.marker < 0) return s.colour;
    if (u < kBand || u > 1 - kBand || v < kBand || v > 1 - kBand) return s.colour;
    const double span = 1.0 - 2 * kMarkerMargin;
    const double mu = (u - kMarkerMargin) / span, mv = (v - kMarkerMargin) / span;
    if (mu < 0 || mu >= 1 || mv < 0 || mv >= 1) return s.tint;
    const int col = std::min(5, static_cast<int>(mu * 6)),
              row = std::min(5, static_cast<int>(mv * 6));
    return markers[s.marker][row * 6 + col] ? s.tint : Vec3(0.04, 0.04, 0.04);
  }

  // Draws the prepared triangles into the G-buffer `g` (reset to the camera's size first; only
  // at g.only's pixels when it is set); `depth_only` writes depth alone. Reads only what
  // prepare() left, so several views may be drawn at once.
  void draw(const Camera& cam, GBuffer& g, bool depth_only) const {
    const Intrinsics& k = cam.intrinsics;
    g.reset(k.width, k.height);
    const Eigen::Matrix3d Rt = cam.world_from_camera.linear().transpose();
    const Vec3 eye = cam.world_from_camera.translation();
    const Vec3 light = options.light_direction.normalized();
    for (const auto& t : tris) {
      // Per-vertex light in the world, then the vertices into the camera frame.
      std::array<Vertex, 3> c;
      std::array<double, 3> amb, dif;
      for (int i = 0; i < 3; ++i) {
        Vec3 n = t.v[i].n.normalized();
        const Vec3 view = (eye - t.v[i].p).normalized();
        if (t.two_sided && n.dot(view) < 0) n = -n;
        amb[i] = options.ambient + options.headlight * std::max(0.0, n.dot(view));
        dif[i] = options.diffuse * std::max(0.0, n.dot(light));
        c[i] = t.v[i];
        c[i].p = Rt * (t.v[i].p - eye);
        // Light terms travel in the normal's slot (x: ambient, y: diffuse) through clipping.
        c[i].n = Vec3(amb[i], dif[i], 0.0);
      }
      std::array<Vertex, 4> poly;
      const int n = clip_near(c, options.near_plane, poly);
      if (n < 3) continue;
      std::array<ScreenVertex, 4> sv;
      for (int i = 0; i < n; ++i) {
        const Vec3& p = poly[i].p;
        sv[i] = {k.fx * p.x() / p.z() + k.cx, k.fy * p.y() / p.z() + k.cy, 1.0 / p.z(), &poly[i],
                 p};
      }
      // Back faces (counter-clockwise from outside shows clockwise here, y pointing down).
      if (!t.two_sided && edge(sv[0], sv[1], sv[2].x, sv[2].y) >= 0) continue;
      const Surface& surf = surfaces[t.surface];
      for (int f = 1; f + 1 < n; ++f) {
        if (depth_only)
          draw_triangle<true>(sv[0], sv[f], sv[f + 1], surf, g);
        else
          draw_triangle<false>(sv[0], sv[f], sv[f + 1], surf, g);
      }
    }
  }

  // One clipped triangle into the G-buffer, its depth alone when `DepthOnly`. What each pixel
  // reads is copied out of the vertices first, so the pixel loop keeps it at hand.
  template <bool DepthOnly>
  void draw_triangle(const ScreenVertex& A, const ScreenVertex& B, const ScreenVertex& C,
                     const Surface& surf, GBuffer& g) const {
    const double iza = A.iz, izb = B.iz, izc = C.iz;
    const Vertex &va = *A.src, &vb = *B.src, &vc = *C.src;
    // Light terms in the normal's slot (x: ambient, y: diffuse), face coordinates.
    const double amb_a = va.n.x(), amb_b = vb.n.x(), amb_c = vc.n.x();
    const double dif_a = va.n.y(), dif_b = vb.n.y(), dif_c = vc.n.y();
    const double ua = va.u, ub = vb.u, uc = vc.u, va_ = va.v, vb_ = vb.v, vc_ = vc.v;
    const bool marker = surf.marker >= 0;
    const Col base = surf.colour.cast<float>();
    float* depth = g.depth.data();
    float* ambient = g.ambient.data();
    float* diffuse = g.diffuse.data();
    Col* colour = g.colour.data();
    const std::size_t width = static_cast<std::size_t>(g.width);
    const double nearest = nearest_depth(A.cam.z(), B.cam.z(), C.cam.z());
    rasterize(A, B, C, g.width, {0, g.height}, g.depth, nearest,
              [&](int x, int y, double b0, double b1, double b2) {
                const double p0 = b0 * iza, p1 = b1 * izb, p2 = b2 * izc;
                const double z = 1.0 / (p0 + p1 + p2);
                const std::size_t idx = static_cast<std::size_t>(y) * width + x;
                if (!(z < depth[idx])) return;
                depth[idx] = static_cast<float>(z);
                if constexpr (DepthOnly) return;
                const double w0 = p0 * z, w1 = p1 * z, w2 = p2 * z;
                ambient[idx] = static_cast<float>(w0 * amb_a + w1 * amb_b + w2 * amb_c);
                diffuse[idx] = static_cast<float>(w0 * dif_a + w1 * dif_b + w2 * dif_c);
                colour[idx] = marker ? surface_colour(surf, w0 * ua + w1 * ub + w2 * uc,
                                                      w0 * va_ + w1 * vb_ + w2 * vc_)
                                           .cast<float>()
                                     : base;
              });
  }

  // Final colours (linear floats) from the G-buffer `g`, with shadows and the background, into
  // `out` (only at g.only's pixels when it is set).
  void resolve(const Camera& cam, bool shadows, const GBuffer& g, std::vector<Col>& out) const {
    const std::uint8_t* only = g.only.empty() ? nullptr : g.only.data();
    const Intrinsics& k = cam.intrinsics;
    const Eigen::Matrix3d R = cam.world_from_camera.linear();
    // Light-space position of pixel (x, y) at depth z: z * (M * ((x - cx) / fx, (y - cy) / fy, 1))
    // + o, affine in x along a row.
    const Eigen::Matrix3d M = shadow.to_light * R;
    const Vec3 o = shadow.to_light * cam.world_from_camera.translation();
    out.resize(g.depth.size());
    const Col sky_top(0.78f, 0.82f, 0.88f), sky_bottom(0.92f, 0.93f, 0.95f);
    const float inv_diffuse =
        options.diffuse > 0 ? static_cast<float>(1.0 / options.diffuse) : 0.0f;
    // The bias depends on the pixel's diffuse term alone, which repeats along a flat face.
    float bias_for = -1.0f;
    double bias = 0.0;
    for (int y = 0; y < g.height; ++y) {
      const float s = static_cast<float>(y) / static_cast<float>(std::max(1, g.height - 1));
      const Col sky = (1 - s) * sky_top + s * sky_bottom;
      const Vec3 row = M * Vec3(-k.cx / k.fx, (y - k.cy) / k.fy, 1.0);
      const Vec3 step = M.col(0) / k.fx;
      for (int x = 0; x < g.width; ++x) {
        const std::size_t i = static_cast<std::size_t>(y) * g.width + x;
        if (only && !only[i]) continue;
        const float z = g.depth[i];
        if (!std::isfinite(z)) {
          out[i] = sky;
          continue;
        }
        float light = g.ambient[i];
        const float diffuse = g.diffuse[i];
        if (diffuse > 0.0f) {
          double lit = 1.0;
          if (shadows) {
            if (diffuse != bias_for) {
              bias_for = diffuse;
              bias = shadow.bias(diffuse * inv_diffuse);
            }
            // z * (row + x * step) + o, one coordinate at a time.
            const double dz = z, dx = x;
            lit = shadow.light(dz * (row.x() + dx * step.x()) + o.x(),
                               dz * (row.y() + dx * step.y()) + o.y(),
                               dz * (row.z() + dx * step.z()) + o.z(), bias);
          }
          light += static_cast<float>(lit) * diffuse;
        }
        out[i] = (g.colour[i] * light).cwiseMin(1.0f).cwiseMax(0.0f);
      }
    }
  }

  // Tessellates the shapes and draws the shadow map (when `shadows`): what every camera of the
  // instant shares.
  void prepare(const std::vector<VisualShape>& shapes, bool shadows) {
    tris.clear();
    surfaces.clear();
    tessellate(shapes, tris, surfaces);
    if (shadows) shadow_map();
  }

  // Colours (linear) of a prepared scene from `cam` into `view`.
  const std::vector<Col>& shade(const Camera& cam, View& view) const {
    draw(cam, view.g, false);
    resolve(cam, options.shadows, view.g, view.out);
    return view.out;
  }

  static void take_depth(const GBuffer& g, DepthImage& depth) {
    depth.width = g.width;
    depth.height = g.height;
    depth.metres.resize(g.depth.size());
    for (std::size_t i = 0; i < g.depth.size(); ++i)
      depth.metres[i] = std::isfinite(g.depth[i]) ? g.depth[i] : 0.0f;
  }

  const std::vector<Col>& render_linear(const std::vector<VisualShape>& shapes, const Camera& cam,
                                        DepthImage* depth) {
    prepare(shapes, options.shadows);
    shade(cam, view);
    if (depth) take_depth(view.g, *depth);
    return view.out;
  }

  // One camera's frame of a prepared scene: depth at the camera's resolution, colour rendered
  // `s` times larger and averaged (s = 1: the same pass gives both).
  void render_view(const Camera& cam, int s, View& v, RgbdFrame& f) const;
};

namespace {

std::uint8_t to_byte(float v) {
  return static_cast<std::uint8_t>(std::clamp(v, 0.0f, 1.0f) * 255.0f + 0.5f);
}

void check_camera(const Camera& c) {
  const Intrinsics& k = c.intrinsics;
  if (k.width <= 0 || k.height <= 0 || k.width > 8192 || k.height > 8192)
    throw InputError("camera '" + c.name + "': image size " + std::to_string(k.width) + "x" +
                     std::to_string(k.height) + " is out of range (1-8192)");
  if (!(k.fx > 0) || !(k.fy > 0) || !std::isfinite(k.cx) || !std::isfinite(k.cy))
    throw InputError("camera '" + c.name + "': focal lengths must be > 0");
  if (!c.world_from_camera.matrix().allFinite())
    throw InputError("camera '" + c.name + "': pose is not finite");
}

}  // namespace

Renderer::Renderer(RenderOptions options) : impl_(std::make_unique<Impl>()) {
  impl_->options = options;
}
Renderer::~Renderer() = default;
Renderer::Renderer(Renderer&&) noexcept = default;
Renderer& Renderer::operator=(Renderer&&) noexcept = default;

namespace {

// Linear colours of a w x h image as rgb8.
RgbImage to_image(const std::vector<Col>& c, int w, int h) {
  RgbImage img;
  img.width = w;
  img.height = h;
  img.pixels.resize(3 * c.size());
  for (std::size_t i = 0; i < c.size(); ++i)
    for (int k = 0; k < 3; ++k) img.pixels[3 * i + k] = to_byte(c[i][k]);
  return img;
}

// Neighbouring pixels whose colours differ by more than this (of 1, in any channel) straddle an
// edge (a silhouette, a marker's cell, a shadow's border): below the sensor's colour noise (2 of
// 255), far below what an edge gives, above what shading changes from pixel to pixel.
constexpr float kEdgeContrast = 1.5f / 255.0f;

bool contrast(const Col& a, const Col& b) { return (a - b).cwiseAbs().maxCoeff() > kEdgeContrast; }

// The pixels of a w x h image of linear colours that differ from one of their eight neighbours
// (`edge`, w x h), as a (w s) x (h s) mask: 1 at each of their s x s finer pixels.
void mark_edges(const std::vector<Col>& c, int w, int h, int s, std::vector<std::uint8_t>& edge,
                std::vector<std::uint8_t>& fine) {
  edge.assign(c.size(), 0);
  const auto at = [w](int x, int y) { return static_cast<std::size_t>(y) * w + x; };
  // Each pair once: right, below-left, below, below-right.
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const std::size_t i = at(x, y);
      const auto pair = [&](int nx, int ny) {
        if (nx < 0 || nx >= w || ny >= h) return;
        const std::size_t j = at(nx, ny);
        if (contrast(c[i], c[j])) edge[i] = edge[j] = 1;
      };
      pair(x + 1, y);
      pair(x - 1, y + 1);
      pair(x, y + 1);
      pair(x + 1, y + 1);
    }
  const std::size_t fw = static_cast<std::size_t>(w) * s;
  fine.assign(fw * static_cast<std::size_t>(h) * s, 0);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      if (!edge[at(x, y)]) continue;
      for (int dy = 0; dy < s; ++dy)
        std::fill_n(fine.begin() + static_cast<std::ptrdiff_t>((y * s + dy) * fw + x * s), s, 1);
    }
}

// A w x h image, as rgb8: at the pixels `fine` marks the average of their s x s finer pixels
// (`fine_c`, (w s) x (h s)), elsewhere the pixel's own colour (`coarse`).
RgbImage blend(const std::vector<Col>& coarse, const std::vector<Col>& fine_c,
               const std::vector<std::uint8_t>& fine, int w, int h, int s) {
  RgbImage img;
  img.width = w;
  img.height = h;
  img.pixels.resize(3 * static_cast<std::size_t>(w) * h);
  const std::size_t fw = static_cast<std::size_t>(w) * s;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * w + x;
      const std::size_t top_left = static_cast<std::size_t>(y) * s * fw + x * s;
      Col sum = coarse[i];
      if (fine[top_left]) {
        sum = Col::Zero();
        for (int dy = 0; dy < s; ++dy)
          for (int dx = 0; dx < s; ++dx) sum += fine_c[top_left + dy * fw + dx];
        sum /= static_cast<float>(s * s);
      }
      for (int k = 0; k < 3; ++k) img.pixels[3 * i + k] = to_byte(sum[k]);
    }
  return img;
}

}  // namespace

void Renderer::Impl::render_view(const Camera& cam, int s, View& v, RgbdFrame& f) const {
  const int w = cam.intrinsics.width, h = cam.intrinsics.height;
  f.camera = cam;
  const std::vector<Col>& coarse = shade(cam, v);
  take_depth(v.g, f.depth);
  if (s == 1) {
    f.color = to_image(coarse, w, h);
    return;
  }
  // Supersampled where it changes something: a pixel whose neighbourhood is flat averages to
  // its centre's colour, so only the others are drawn s times finer.
  mark_edges(coarse, w, h, s, v.edges, v.fine.only);
  const Camera fine = cam.resized(w * s, h * s);
  draw(fine, v.fine, false);
  resolve(fine, options.shadows, v.fine, v.fine_out);
  f.color = blend(coarse, v.fine_out, v.fine.only, w, h, s);
}

RgbdFrame Renderer::render(const std::vector<VisualShape>& shapes, const Camera& camera) const {
  check_camera(camera);
  RgbdFrame f;
  f.camera = camera;
  const std::vector<Col>& c = impl_->render_linear(shapes, camera, &f.depth);
  f.color = to_image(c, camera.intrinsics.width, camera.intrinsics.height);
  return f;
}

RgbImage Renderer::render_color(const std::vector<VisualShape>& shapes, const Camera& camera,
                                int supersample) const {
  check_camera(camera);
  Impl& m = *impl_;
  m.prepare(shapes, m.options.shadows);
  RgbdFrame f;
  m.render_view(camera, std::clamp(supersample, 1, 4), m.view, f);
  return std::move(f.color);
}

std::vector<DepthImage> Renderer::render_depths(const std::vector<VisualShape>& shapes,
                                                const std::vector<Camera>& cameras) const {
  for (const auto& c : cameras) check_camera(c);
  Impl& m = *impl_;
  m.prepare(shapes, false);  // depth only: no shadows
  if (m.extra.size() + 1 < cameras.size()) m.extra.resize(cameras.size() - 1);
  std::vector<DepthImage> depths(cameras.size());
  const auto one = [&](std::size_t i) {
    View& v = i == 0 ? m.view : m.extra[i - 1];
    m.draw(cameras[i], v.g, true);
    Impl::take_depth(v.g, depths[i]);
  };
  for_each_on_threads(cameras.size(), one);
  return depths;
}

std::vector<RgbdFrame> Renderer::render_views(
    const std::vector<VisualShape>& shapes, const std::vector<Camera>& cameras,
    const std::vector<int>& supersample,
    const std::function<void(std::size_t, const RgbdFrame&)>& each) const {
  if (supersample.size() != cameras.size())
    throw InputError("render_views: " + std::to_string(supersample.size()) +
                     " supersampling factors for " + std::to_string(cameras.size()) + " cameras");
  for (const auto& c : cameras) check_camera(c);
  Impl& m = *impl_;
  m.prepare(shapes, m.options.shadows);
  if (m.extra.size() + 1 < cameras.size()) m.extra.resize(cameras.size() - 1);
  std::vector<RgbdFrame> frames(cameras.size());
  const auto one = [&](std::size_t i) {
    m.render_view(cameras[i], std::clamp(supersample[i], 1, 4), i == 0 ? m.view : m.extra[i - 1],
                  frames[i]);
    if (each) each(i, frames[i]);
  };
  // One thread per further camera; each draws into its own view of the shared triangles.
  for_each_on_threads(cameras.size(), one);
  return frames;
}

double marker_side_fraction() { return 1.0 - 2.0 * kMarkerMargin; }

std::vector<std::uint8_t> aruco_marker_bits(int id) {
  if (id < 0 || id >= 50)
    throw InputError("ArUco id " + std::to_string(id) + " is not in DICT_4X4_50 (0-49)");
  const cv::Ptr<cv::aruco::Dictionary> dict =
      cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50);
  cv::Mat img;
  cv::aruco::drawMarker(dict, id, 6, img, 1);  // one pixel per cell, border included
  std::vector<std::uint8_t> bits(36);
  for (int r = 0; r < 6; ++r)
    for (int c = 0; c < 6; ++c) bits[r * 6 + c] = img.at<std::uint8_t>(r, c) > 127 ? 1 : 0;
  return bits;
}

namespace {

// OpenCV's channel order for an RGB image; `what` names it in the error.
cv::Mat to_bgr(const RgbImage& image, const std::string& what) {
  if (image.width <= 0 || image.height <= 0 ||
      image.pixels.size() != 3 * static_cast<std::size_t>(image.width) * image.height)
    throw InputError("cannot write " + what + ": the image is empty or malformed");
  cv::Mat bgr(image.height, image.width, CV_8UC3);
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) {
      const std::uint8_t* p = image.at(x, y);
      bgr.at<cv::Vec3b>(y, x) = cv::Vec3b(p[2], p[1], p[0]);
    }
  return bgr;
}

}  // namespace

std::vector<std::uint8_t> encode_png(const RgbImage& image) {
  const cv::Mat bgr = to_bgr(image, "a PNG");
  std::vector<std::uint8_t> bytes;
  bool ok = false;
  try {
    ok = cv::imencode(".png", bgr, bytes);
  } catch (const cv::Exception& e) {
    throw InputError(std::string("cannot encode a PNG: ") + e.what());
  }
  if (!ok) throw InputError("cannot encode a PNG (OpenCV has no PNG encoder)");
  return bytes;
}

void write_png(const std::string& path, const RgbImage& image) {
  const cv::Mat bgr = to_bgr(image, "'" + path + "'");
  bool ok = false;
  try {
    ok = cv::imwrite(path, bgr);
  } catch (const cv::Exception& e) {
    throw InputError("cannot write '" + path + "': " + e.what());
  }
  if (!ok) throw InputError("cannot write '" + path + "' (is the directory there, is it a .png?)");
}

void write_depth_png(const std::string& path, const DepthImage& depth) {
  if (depth.width <= 0 || depth.height <= 0)
    throw InputError("cannot write '" + path + "': empty depth");
  cv::Mat mm(depth.height, depth.width, CV_16UC1);
  for (int y = 0; y < depth.height; ++y)
    for (int x = 0; x < depth.width; ++x)
      mm.at<std::uint16_t>(y, x) =
          static_cast<std::uint16_t>(std::clamp(std::lround(depth.at(x, y) * 1000.0), 0L, 65535L));
  bool ok = false;
  try {
    ok = cv::imwrite(path, mm);
  } catch (const cv::Exception& e) {
    throw InputError("cannot write '" + path + "': " + e.what());
  }
  if (!ok) throw InputError("cannot write '" + path + "'");
}

}  // namespace narrate::sim
