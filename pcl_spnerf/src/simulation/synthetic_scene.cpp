/*
 * pcl_spnerf — the built-in demo scene: layout, ray casting, point sampling, tessellation.
 */
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/simulation/synthetic_scene.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace pcl
{
namespace spnerf
{
namespace simulation
{
using namespace io; // the types this module builds on

namespace
{
constexpr float kPi = 3.14159265358979323846f;
const char* const kSource = "synthetic scene";

/** \brief PCG32 (O'Neill), with hand-written distributions so results do not depend on the
  * standard library's implementation of std::*_distribution. */
class Pcg32
{
public:
  Pcg32 (std::uint64_t seed, std::uint64_t stream)
  {
    inc_ = (stream << 1u) | 1u;
    next ();
    state_ += seed;
    next ();
  }

  std::uint32_t next ()
  {
    const std::uint64_t old = state_;
    state_ = old * 6364136223846793005ULL + inc_;
    const std::uint32_t xorshifted = static_cast<std::uint32_t> (((old >> 18u) ^ old) >> 27u);
    const std::uint32_t rot = static_cast<std::uint32_t> (old >> 59u);
    return (xorshifted >> rot) | (xorshifted << ((32u - rot) & 31u));
  }

  /** \brief Uniform in [0, 1) with 24 bits. */
  float uniform () { return static_cast<float> (next () >> 8) * (1.f / 16777216.f); }

  /** \brief Uniform in [a, b). */
  float uniform (float a, float b) { return a + (b - a) * uniform (); }

  /** \brief Integer uniform in [0, n). */
  int below (int n) { return std::min (n - 1, static_cast<int> (uniform () * static_cast<float> (n))); }

private:
  std::uint64_t state_ = 0;
  std::uint64_t inc_ = 0;
};

// ---------------------------------------------------------------------------------------
// Procedural noise
// ---------------------------------------------------------------------------------------
inline std::uint32_t
hash3 (std::int32_t x, std::int32_t y, std::int32_t z, std::uint32_t seed)
{
  std::uint32_t h = seed * 0x9E3779B1u;
  h ^= static_cast<std::uint32_t> (x) * 0x85EBCA77u;
  h = (h << 13) | (h >> 19);
  h ^= static_cast<std::uint32_t> (y) * 0xC2B2AE3Du;
  h = (h << 13) | (h >> 19);
  h ^= static_cast<std::uint32_t> (z) * 0x27D4EB2Fu;
  h ^= h >> 16;
  h *= 0x85EBCA6Bu;
  h ^= h >> 13;
  h *= 0xC2B2AE35u;
  h ^= h >> 16;
  return h;
}

inline float
hashFloat (std::int32_t x, std::int32_t y, std::int32_t z, std::uint32_t seed)
{
  return static_cast<float> (hash3 (x, y, z, seed) >> 8) * (1.f / 16777216.f);
}

inline float
smooth (float t)
{
  return t * t * (3.f - 2.f * t);
}

/** \brief Trilinear value noise in [0, 1). */
float
valueNoise (const Eigen::Vector3f& p, std::uint32_t seed)
{
  const float fx = std::floor (p.x ()), fy = std::floor (p.y ()), fz = std::floor (p.z ());
  const auto ix = static_cast<std::int32_t> (fx), iy = static_cast<std::int32_t> (fy),
             iz = static_cast<std::int32_t> (fz);
  const float tx = smooth (p.x () - fx), ty = smooth (p.y () - fy), tz = smooth (p.z () - fz);
  float c[2][2][2];
  for (int a = 0; a < 2; ++a)
    for (int b = 0; b < 2; ++b)
      for (int d = 0; d < 2; ++d)
        c[a][b][d] = hashFloat (ix + a, iy + b, iz + d, seed);
  const auto lerp = [] (float u, float v, float t) { return u + (v - u) * t; };
  const float x00 = lerp (c[0][0][0], c[1][0][0], tx), x10 = lerp (c[0][1][0], c[1][1][0], tx);
  const float x01 = lerp (c[0][0][1], c[1][0][1], tx), x11 = lerp (c[0][1][1], c[1][1][1], tx);
  return lerp (lerp (x00, x10, ty), lerp (x01, x11, ty), tz);
}

/** \brief Three octaves of value noise, in [0, 1). */
float
fbm (const Eigen::Vector3f& p, std::uint32_t seed)
{
  return 0.5714f * valueNoise (p, seed) + 0.2857f * valueNoise (2.03f * p, seed + 1u) +
         0.1429f * valueNoise (4.07f * p, seed + 2u);
}

inline Eigen::Vector3f
mix (const Eigen::Vector3f& a, const Eigen::Vector3f& b, float t)
{
  return a + (b - a) * t;
}

inline float
fract (float x)
{
  return x - std::floor (x);
}

// ---------------------------------------------------------------------------------------
// Albedo and shading
// ---------------------------------------------------------------------------------------

/** \brief 2D coordinates on a surface from the local point and the local normal. */
inline Eigen::Vector2f
faceCoords (const Eigen::Vector3f& q, const Eigen::Vector3f& n)
{
  const Eigen::Vector3f a = n.cwiseAbs ();
  if (a.x () >= a.y () && a.x () >= a.z ())
    return {q.y (), q.z ()};
  if (a.y () >= a.z ())
    return {q.x (), q.z ()};
  return {q.x (), q.y ()};
}

Eigen::Vector3f
paintingAlbedo (const SyntheticPrimitive& p, float u, float v)
{
  // u, v in [0, 1] over the canvas: a small landscape (sky, sun, hills, lake).
  const std::uint32_t s = p.texture_seed;
  const float sun_x = 0.25f + 0.5f * hashFloat (1, 2, 3, s), sun_y = 0.68f + 0.15f * hashFloat (4, 5, 6, s);
  const Eigen::Vector3f sky_top (0.20f, 0.35f, 0.75f), sky_low (0.85f, 0.65f, 0.45f);
  Eigen::Vector3f c = mix (sky_low, sky_top, std::clamp ((v - 0.4f) / 0.6f, 0.f, 1.f));
  const float dsun = std::hypot (u - sun_x, (v - sun_y) * 0.75f);
  if (dsun < 0.09f)
    c = Eigen::Vector3f (0.98f, 0.85f, 0.35f);
  const float hill1 = 0.42f + 0.10f * std::sin (6.f * u + 7.f * hashFloat (7, 8, 9, s));
  const float hill2 = 0.30f + 0.08f * std::sin (11.f * u + 2.f);
  if (v < hill1)
    c = Eigen::Vector3f (0.20f, 0.45f, 0.18f) * (0.8f + 0.4f * valueNoise ({u * 30.f, v * 30.f, 0.f}, s));
  if (v < hill2)
    c = Eigen::Vector3f (0.12f, 0.32f, 0.12f);
  if (v < 0.16f)
    c = Eigen::Vector3f (0.15f, 0.30f, 0.55f) * (0.85f + 0.3f * std::sin (90.f * v));
  return c;
}

/** \brief Albedo (linear, [0, 1]) of primitive p at local point q with local normal n. */
Eigen::Vector3f
albedo (const SyntheticPrimitive& p, const Eigen::Vector3f& q, const Eigen::Vector3f& n)
{
  const std::uint32_t s = p.texture_seed;
  switch (p.texture) {
    case SyntheticTexture::Plain:
    case SyntheticTexture::Emissive:
      return p.color * (0.94f + 0.12f * valueNoise (q * 9.f, s));
    case SyntheticTexture::Wood: {
      const float warp = 2.5f * fbm (Eigen::Vector3f (q.x () * 1.5f, q.y () * 9.f, q.z () * 9.f), s);
      const float ring = 0.5f + 0.5f * std::sin (2.f * kPi * ((q.y () + 0.6f * q.z ()) / p.scale + warp));
      return mix (p.color, p.color2, ring * ring * ring) * (0.92f + 0.16f * valueNoise (q * 25.f, s + 7u));
    }
    case SyntheticTexture::Planks: {
      const Eigen::Vector2f uv = faceCoords (q, n);
      const float w = p.scale, len = 1.3f;
      const float row = std::floor (uv.y () / w);
      const float offset = hashFloat (static_cast<std::int32_t> (row), 3, 7, s) * len;
      const float col = std::floor ((uv.x () + offset) / len);
      const float fu = fract ((uv.x () + offset) / len) * len, fv = fract (uv.y () / w) * w;
      const float tone =
          0.8f + 0.35f * hashFloat (static_cast<std::int32_t> (row), static_cast<std::int32_t> (col), 1, s);
      const float warp = 2.f * fbm (Eigen::Vector3f (uv.x () * 1.2f, uv.y () * 14.f, row), s + 3u);
      const float grain = 0.5f + 0.5f * std::sin (2.f * kPi * (uv.y () * 22.f + warp));
      Eigen::Vector3f c = mix (p.color, p.color2, grain * grain) * tone;
      if (fu < 0.004f || fv < 0.003f)
        c *= 0.45f; // seams
      return c;
    }
    case SyntheticTexture::Checker: {
      Eigen::Vector2f uv = faceCoords (q, n);
      int parity;
      if (p.shape == SyntheticShape::Box)
        parity =
            (static_cast<int> (std::floor (uv.x () / p.scale)) + static_cast<int> (std::floor (uv.y () / p.scale))) & 1;
      else {
        // on round shapes: slices around the local z axis (a beach ball)
        const float a = std::atan2 (q.y (), q.x ());
        parity = static_cast<int> (std::floor ((a + kPi) / (2.f * kPi) * 6.f)) & 1;
      }
      const Eigen::Vector3f c = parity ? p.color2 : p.color;
      return c * (0.93f + 0.1f * valueNoise (q * 12.f, s));
    }
    case SyntheticTexture::Noise: {
      const float t = fbm (q / p.scale, s);
      return mix (p.color, p.color2, std::clamp (1.6f * t - 0.3f, 0.f, 1.f));
    }
    case SyntheticTexture::Fabric: {
      const Eigen::Vector2f uv = faceCoords (q, n);
      const float weave =
          0.5f + 0.25f * (std::sin (uv.x () * 2.f * kPi / p.scale) + std::sin (uv.y () * 2.f * kPi / p.scale));
      return mix (p.color, p.color2, 0.35f * weave + 0.4f * fbm (q * 6.f, s));
    }
    case SyntheticTexture::Painting: {
      // canvas on the local +y face, inside a frame of width 0.04 m
      const float border = 0.045f;
      if (n.y () > 0.5f && std::abs (q.x ()) < p.half.x () - border && std::abs (q.z ()) < p.half.z () - border) {
        const float u = (q.x () + p.half.x () - border) / (2.f * (p.half.x () - border));
        const float v = (q.z () + p.half.z () - border) / (2.f * (p.half.z () - border));
        return paintingAlbedo (p, u, v);
      }
      return p.color2 * (0.9f + 0.2f * valueNoise (q * 40.f, s));
    }
  }
  return p.color;
}

/** \brief A point light (position, colour intensity). */
struct Light
{
  Eigen::Vector3f position;
  Eigen::Vector3f intensity;
};

/** \brief The cone from a light that holds a primitive's bounding sphere (shadow-ray
  * culling; conservative, so culling never changes a result). */
struct LightCone
{
  Eigen::Vector3f dir = Eigen::Vector3f::UnitZ (); ///< unit, light -> sphere centre
  float cos_half = -1.f;                           ///< rays from the light with w . dir below this miss
  float near = 0.f;                                ///< the sphere's nearest distance to the light
  bool always = true;                              ///< the light is inside the sphere: always test
};

/** \brief What shadow rays need: the primitives and, per light, each primitive's cone. */
struct ShadowCaster
{
  const std::vector<SyntheticPrimitive>* prims = nullptr;
  std::vector<Eigen::Matrix3f> Rt;           ///< world-to-local rotations
  std::vector<std::vector<LightCone>> cones; ///< [light][primitive]
};

ShadowCaster
makeShadowCaster (const std::vector<SyntheticPrimitive>& prims, const std::vector<Light>& lights);

bool
occluded (const ShadowCaster& sc, std::size_t light, const Eigen::Vector3f& from, const Eigen::Vector3f& to);

/** \brief View-independent Lambertian shading with hard shadows of the point lights (when
  * `sc` is given): linear radiance -> 8-bit sRGB. */
std::array<std::uint8_t, 3>
shade (const SyntheticPrimitive& p, const Eigen::Vector3f& world, const Eigen::Vector3f& q,
       const Eigen::Vector3f& n_local, const Eigen::Vector3f& n_world, const std::vector<Light>& lights,
       const ShadowCaster* sc)
{
  const Eigen::Vector3f a = albedo (p, q, n_local);
  Eigen::Vector3f radiance;
  if (p.texture == SyntheticTexture::Emissive)
    radiance = a * 1.3f;
  else {
    // hemispherical ambient: brighter from above
    Eigen::Vector3f e = Eigen::Vector3f::Constant (0.22f + 0.08f * n_world.z ());
    for (std::size_t li = 0; li < lights.size (); ++li) {
      const Light& l = lights[li];
      Eigen::Vector3f d = l.position - world;
      const float d2 = d.squaredNorm ();
      d /= std::sqrt (d2);
      const float c = n_world.dot (d);
      if (c > 0.f && !(sc && occluded (*sc, li, world + 2e-3f * n_world, l.position)))
        e += l.intensity * (c / (1.f + 0.25f * d2));
    }
    radiance = a.cwiseProduct (e);
  }
  std::array<std::uint8_t, 3> out;
  for (int k = 0; k < 3; ++k) {
    // simple filmic-ish tone curve, then gamma 2.2
    const float x = std::max (0.f, radiance[k]);
    const float t = x / (1.f + 0.35f * x);
    const float g = std::pow (std::min (1.f, t * 1.25f), 1.f / 2.2f);
    out[k] = static_cast<std::uint8_t> (std::lround (std::clamp (g, 0.f, 1.f) * 255.f));
  }
  return out;
}

// ---------------------------------------------------------------------------------------
// Geometry: intersection, inside test
// ---------------------------------------------------------------------------------------

/** \brief Ray/primitive intersection in the local frame: nearest t > t_min (the ray origin
  * outside the primitive); the local normal at the hit. */
bool
intersectLocal (const SyntheticPrimitive& p, const Eigen::Vector3f& o, const Eigen::Vector3f& d, float t_min,
                float& t_hit, Eigen::Vector3f& n)
{
  const Eigen::Vector3f& h = p.half;
  switch (p.shape) {
    case SyntheticShape::Box: {
      float tn = -std::numeric_limits<float>::infinity (), tf = std::numeric_limits<float>::infinity ();
      int axis = -1;
      for (int k = 0; k < 3; ++k) {
        if (d[k] == 0.f) {
          if (o[k] < -h[k] || o[k] > h[k])
            return false;
          continue;
        }
        const float inv = 1.f / d[k];
        float t1 = (-h[k] - o[k]) * inv, t2 = (h[k] - o[k]) * inv;
        if (t1 > t2)
          std::swap (t1, t2);
        if (t1 > tn) {
          tn = t1;
          axis = k;
        }
        tf = std::min (tf, t2);
      }
      if (tn > tf || tn <= t_min || axis < 0)
        return false;
      t_hit = tn;
      n = Eigen::Vector3f::Zero ();
      n[axis] = d[axis] > 0.f ? -1.f : 1.f;
      return true;
    }
    case SyntheticShape::Ellipsoid: {
      const Eigen::Vector3f os = o.cwiseQuotient (h), ds = d.cwiseQuotient (h);
      const float a = ds.squaredNorm (), b = os.dot (ds), c = os.squaredNorm () - 1.f;
      const float disc = b * b - a * c;
      if (disc < 0.f)
        return false;
      const float t = (-b - std::sqrt (disc)) / a;
      if (t <= t_min)
        return false;
      t_hit = t;
      n = (o + t * d).cwiseQuotient (h.cwiseProduct (h)).normalized ();
      return true;
    }
    case SyntheticShape::Cylinder: {
      const float r = h.x (), hz = h.z ();
      float best = std::numeric_limits<float>::infinity ();
      const float a = d.x () * d.x () + d.y () * d.y ();
      if (a > 0.f) {
        const float b = o.x () * d.x () + o.y () * d.y ();
        const float c = o.x () * o.x () + o.y () * o.y () - r * r;
        const float disc = b * b - a * c;
        if (disc >= 0.f) {
          const float t = (-b - std::sqrt (disc)) / a;
          const float z = o.z () + t * d.z ();
          if (t > t_min && std::abs (z) <= hz) {
            best = t;
            n = Eigen::Vector3f (o.x () + t * d.x (), o.y () + t * d.y (), 0.f) / r;
          }
        }
      }
      if (d.z () != 0.f) {
        const float zc = d.z () > 0.f ? -hz : hz; // the cap facing the ray
        const float t = (zc - o.z ()) / d.z ();
        if (t > t_min && t < best) {
          const float x = o.x () + t * d.x (), y = o.y () + t * d.y ();
          if (x * x + y * y <= r * r) {
            best = t;
            n = Eigen::Vector3f (0.f, 0.f, zc > 0.f ? 1.f : -1.f);
          }
        }
      }
      if (!std::isfinite (best))
        return false;
      t_hit = best;
      return true;
    }
  }
  return false;
}

/** \brief True when the local point q is strictly inside the primitive. */
bool
insideLocal (const SyntheticPrimitive& p, const Eigen::Vector3f& q)
{
  const Eigen::Vector3f& h = p.half;
  switch (p.shape) {
    case SyntheticShape::Box:
      return std::abs (q.x ()) < h.x () && std::abs (q.y ()) < h.y () && std::abs (q.z ()) < h.z ();
    case SyntheticShape::Ellipsoid:
      return q.cwiseQuotient (h).squaredNorm () < 1.f;
    case SyntheticShape::Cylinder:
      return std::abs (q.z ()) < h.z () && q.x () * q.x () + q.y () * q.y () < h.x () * h.x ();
  }
  return false;
}

void
computeBounds (SyntheticPrimitive& p)
{
  // the bounding box of the local box [-h, h] (ellipsoids and cylinders fit in it)
  const Eigen::Vector3f ext = p.R.cwiseAbs () * p.half;
  p.aabb_min = p.center - ext - Eigen::Vector3f::Constant (1e-4f);
  p.aabb_max = p.center + ext + Eigen::Vector3f::Constant (1e-4f);
}

inline bool
rayHitsAabb (const Eigen::Vector3f& o, const Eigen::Vector3f& inv_d, const Eigen::Vector3f& lo,
             const Eigen::Vector3f& hi, float t_max)
{
  float tn = 0.f, tf = t_max;
  for (int k = 0; k < 3; ++k) {
    float t1 = (lo[k] - o[k]) * inv_d[k], t2 = (hi[k] - o[k]) * inv_d[k];
    if (t1 > t2)
      std::swap (t1, t2);
    // NaN (0 * inf) compares false and leaves the interval unchanged
    if (t1 > tn)
      tn = t1;
    if (t2 < tf)
      tf = t2;
  }
  return tn <= tf;
}

ShadowCaster
makeShadowCaster (const std::vector<SyntheticPrimitive>& prims, const std::vector<Light>& lights)
{
  ShadowCaster sc;
  sc.prims = &prims;
  for (const SyntheticPrimitive& p : prims)
    sc.Rt.push_back (p.R.transpose ());
  for (const Light& l : lights) {
    std::vector<LightCone> cones (prims.size ());
    for (std::size_t i = 0; i < prims.size (); ++i) {
      const Eigen::Vector3f v = prims[i].center - l.position;
      const float dist = v.norm (), r = prims[i].half.norm () * 1.001f + 1e-3f;
      LightCone& c = cones[i];
      if (dist <= r + 1e-2f)
        continue; // always test
      c.always = false;
      c.dir = v / dist;
      const float sn = r / dist;
      c.cos_half = std::sqrt (std::max (0.f, 1.f - sn * sn)) - 1e-3f;
      c.near = dist - r - 1e-3f;
    }
    sc.cones.push_back (std::move (cones));
  }
  return sc;
}

/** \brief True when the segment from..to (to = light `light`) hits a primitive. */
bool
occluded (const ShadowCaster& sc, std::size_t light, const Eigen::Vector3f& from, const Eigen::Vector3f& to)
{
  const Eigen::Vector3f d = to - from, inv_d = d.cwiseInverse ();
  const float len = d.norm ();
  const Eigen::Vector3f w = -d / len; // light -> point
  const std::vector<SyntheticPrimitive>& prims = *sc.prims;
  const std::vector<LightCone>& cones = sc.cones[light];
  for (std::size_t i = 0; i < prims.size (); ++i) {
    const LightCone& c = cones[i];
    if (!c.always && (c.near > len || w.dot (c.dir) < c.cos_half))
      continue;
    const SyntheticPrimitive& p = prims[i];
    if (!rayHitsAabb (from, inv_d, p.aabb_min, p.aabb_max, 1.f))
      continue;
    float t;
    Eigen::Vector3f n;
    if (intersectLocal (p, sc.Rt[i] * (from - p.center), sc.Rt[i] * d, 0.f, t, n) && t < 1.f)
      return true;
  }
  return false;
}

/** \brief True when a point (offset from a surface of primitive `self` along its normal) is
  * hidden: outside the room or inside any other primitive. */
bool
hiddenPoint (const SyntheticScene& scene, const Eigen::Vector3f& x, std::size_t self)
{
  for (int k = 0; k < 3; ++k)
    if (x[k] <= scene.room_min[k] || x[k] >= scene.room_max[k])
      return true;
  for (std::size_t i = 0; i < scene.primitives.size (); ++i) {
    const SyntheticPrimitive& p = scene.primitives[i];
    if (i == self)
      continue;
    if ((x.array () < p.aabb_min.array ()).any () || (x.array () > p.aabb_max.array ()).any ())
      continue;
    if (insideLocal (p, p.R.transpose () * (x - p.center)))
      return true;
  }
  return false;
}

std::vector<Light>
sceneLights (const SyntheticScene& scene)
{
  const Eigen::Vector3f size = scene.room_max - scene.room_min;
  const float z = scene.room_max.z () - 0.35f;
  return {
      {scene.room_min + Eigen::Vector3f (0.32f * size.x (), 0.45f * size.y (), 0.f) + Eigen::Vector3f (0, 0, z),
       Eigen::Vector3f (1.45f, 1.32f, 1.12f)},
      {scene.room_min + Eigen::Vector3f (0.74f * size.x (), 0.6f * size.y (), 0.f) + Eigen::Vector3f (0, 0, z),
       Eigen::Vector3f (1.05f, 1.1f, 1.25f)},
  };
}

// ---------------------------------------------------------------------------------------
// Layouts
// ---------------------------------------------------------------------------------------
enum Class : int
{
  kWall = 0,
  kFloor,
  kCeiling,
  kTable,
  kChair,
  kCabinet,
  kSofa,
  kLamp,
  kPlant,
  kPicture,
  kDoor,
  kBox,
  kBall,
  kRug,
  kNumClasses
};

inline Eigen::Matrix3f
rotZ (float yaw)
{
  return Eigen::AngleAxisf (yaw, Eigen::Vector3f::UnitZ ()).toRotationMatrix ();
}

/** \brief Adds primitives in an object frame (origin on the floor, yaw about z). */
class Builder
{
public:
  Builder (std::vector<SyntheticPrimitive>& prims, Pcg32& rng) : prims_ (prims), rng_ (rng) {}

  /** \brief Sets the current object frame. */
  void frame (const Eigen::Vector3f& origin, float yaw)
  {
    origin_ = origin;
    R_ = rotZ (yaw);
  }

  SyntheticPrimitive& add (SyntheticShape shape, int label, const Eigen::Vector3f& local_center,
                           const Eigen::Vector3f& half, SyntheticTexture tex, const Eigen::Vector3f& c1,
                           const Eigen::Vector3f& c2 = Eigen::Vector3f::Zero (), float scale = 0.1f,
                           const Eigen::Matrix3f& local_R = Eigen::Matrix3f::Identity ())
  {
    SyntheticPrimitive p;
    p.shape = shape;
    p.label = label;
    p.center = origin_ + R_ * local_center;
    p.R = R_ * local_R;
    p.half = half;
    p.texture = tex;
    p.color = c1;
    p.color2 = c2;
    p.scale = scale;
    p.texture_seed = rng_.next ();
    prims_.push_back (p);
    return prims_.back ();
  }

  SyntheticPrimitive& box (int label, const Eigen::Vector3f& lo, const Eigen::Vector3f& hi, SyntheticTexture tex,
                           const Eigen::Vector3f& c1, const Eigen::Vector3f& c2 = Eigen::Vector3f::Zero (),
                           float scale = 0.1f)
  {
    return add (SyntheticShape::Box, label, 0.5f * (lo + hi), 0.5f * (hi - lo), tex, c1, c2, scale);
  }

  /** \brief A cylinder standing on local z from z0 to z1. */
  SyntheticPrimitive& cylinder (int label, float x, float y, float z0, float z1, float r, SyntheticTexture tex,
                                const Eigen::Vector3f& c1, const Eigen::Vector3f& c2 = Eigen::Vector3f::Zero (),
                                float scale = 0.1f)
  {
    return add (SyntheticShape::Cylinder, label, Eigen::Vector3f (x, y, 0.5f * (z0 + z1)),
                Eigen::Vector3f (r, r, 0.5f * (z1 - z0)), tex, c1, c2, scale);
  }

  SyntheticPrimitive& ellipsoid (int label, const Eigen::Vector3f& c, const Eigen::Vector3f& semi, SyntheticTexture tex,
                                 const Eigen::Vector3f& c1, const Eigen::Vector3f& c2 = Eigen::Vector3f::Zero (),
                                 float scale = 0.1f)
  {
    return add (SyntheticShape::Ellipsoid, label, c, semi, tex, c1, c2, scale);
  }

  /** \brief Colour jitter: multiplies each channel by 1 +- amount. */
  Eigen::Vector3f jitter (const Eigen::Vector3f& c, float amount = 0.08f)
  {
    Eigen::Vector3f out;
    for (int k = 0; k < 3; ++k)
      out[k] = std::clamp (c[k] * (1.f + amount * (2.f * rng_.uniform () - 1.f)), 0.f, 1.f);
    return out;
  }

  Pcg32& rng () { return rng_; }

private:
  std::vector<SyntheticPrimitive>& prims_;
  Pcg32& rng_;
  Eigen::Vector3f origin_ = Eigen::Vector3f::Zero ();
  Eigen::Matrix3f R_ = Eigen::Matrix3f::Identity ();
};

using V3 = Eigen::Vector3f;

void
addTable (Builder& b, const V3& at, float yaw, float lx, float ly, float height)
{
  b.frame (at, yaw);
  const V3 wood = b.jitter (V3 (0.55f, 0.33f, 0.17f)), dark = b.jitter (V3 (0.32f, 0.17f, 0.08f));
  b.box (kTable, V3 (-lx / 2, -ly / 2, height - 0.04f), V3 (lx / 2, ly / 2, height), SyntheticTexture::Wood, wood, dark,
         0.045f);
  const float ix = lx / 2 - 0.07f, iy = ly / 2 - 0.07f;
  for (int sx = -1; sx <= 1; sx += 2)
    for (int sy = -1; sy <= 1; sy += 2)
      b.cylinder (kTable, sx * ix, sy * iy, 0.f, height - 0.04f, 0.028f, SyntheticTexture::Wood, dark, wood, 0.02f);
  // an apron under the top
  b.box (kTable, V3 (-ix, -iy, height - 0.12f), V3 (ix, iy, height - 0.04f), SyntheticTexture::Plain, dark);
}

void
addChair (Builder& b, const V3& at, float yaw, const V3& color)
{
  // local frame: the sitter faces +x, the back is at -x
  b.frame (at, yaw);
  const float s = 0.22f, seat = 0.46f;
  const V3 leg = b.jitter (V3 (0.22f, 0.2f, 0.2f));
  b.box (kChair, V3 (-s, -s, seat - 0.05f), V3 (s, s, seat), SyntheticTexture::Fabric, color, 0.7f * color, 0.012f);
  b.box (kChair, V3 (-s, -s, seat), V3 (-s + 0.05f, s, seat + 0.48f), SyntheticTexture::Fabric, color, 0.7f * color,
         0.012f);
  const float l = s - 0.03f;
  for (int sx = -1; sx <= 1; sx += 2)
    for (int sy = -1; sy <= 1; sy += 2)
      b.box (kChair, V3 (sx * l - 0.018f, sy * l - 0.018f, 0.f), V3 (sx * l + 0.018f, sy * l + 0.018f, seat - 0.05f),
             SyntheticTexture::Plain, leg);
}

void
addSofa (Builder& b, const V3& at, float yaw, float length)
{
  // local frame: faces +x, back at -x, centred on y
  b.frame (at, yaw);
  const V3 c = b.jitter (V3 (0.16f, 0.28f, 0.45f), 0.2f), c2 = 0.75f * c;
  const float d = 0.9f, hl = length / 2;
  b.box (kSofa, V3 (-d / 2, -hl, 0.08f), V3 (d / 2, hl, 0.42f), SyntheticTexture::Fabric, c, c2, 0.015f);
  b.box (kSofa, V3 (-d / 2, -hl, 0.42f), V3 (-d / 2 + 0.22f, hl, 0.85f), SyntheticTexture::Fabric, c, c2, 0.015f);
  b.box (kSofa, V3 (-d / 2, -hl, 0.42f), V3 (d / 2, -hl + 0.18f, 0.62f), SyntheticTexture::Fabric, c2, c, 0.015f);
  b.box (kSofa, V3 (-d / 2, hl - 0.18f, 0.42f), V3 (d / 2, hl, 0.62f), SyntheticTexture::Fabric, c2, c, 0.015f);
  const int cushions = 2 + (length > 1.8f ? 1 : 0);
  const float w = (length - 0.36f) / cushions;
  for (int i = 0; i < cushions; ++i) {
    const float y = -hl + 0.18f + w * (i + 0.5f);
    b.ellipsoid (kSofa, V3 (0.02f, y, 0.45f), V3 (0.34f, 0.48f * w, 0.07f), SyntheticTexture::Fabric, 1.12f * c, c,
                 0.015f);
  }
  // feet
  for (int sx = -1; sx <= 1; sx += 2)
    for (int sy = -1; sy <= 1; sy += 2)
      b.cylinder (kSofa, sx * (d / 2 - 0.06f), sy * (hl - 0.06f), 0.f, 0.08f, 0.03f, SyntheticTexture::Plain,
                  V3 (0.1f, 0.07f, 0.05f));
}

void
addCabinet (Builder& b, const V3& at, float yaw, float lx, float ly, float height)
{
  // local frame: front faces +x
  b.frame (at, yaw);
  const V3 c = b.jitter (V3 (0.62f, 0.44f, 0.28f)), c2 = b.jitter (V3 (0.46f, 0.3f, 0.17f));
  b.box (kCabinet, V3 (-lx / 2, -ly / 2, 0.f), V3 (lx / 2, ly / 2, height), SyntheticTexture::Wood, c, c2, 0.09f);
  // door panels with knobs
  const int doors = ly > 0.7f ? 2 : 1;
  const float w = (ly - 0.06f) / doors;
  for (int i = 0; i < doors; ++i) {
    const float y0 = -ly / 2 + 0.03f + i * w;
    b.box (kCabinet, V3 (lx / 2, y0 + 0.01f, 0.08f), V3 (lx / 2 + 0.015f, y0 + w - 0.01f, height - 0.05f),
           SyntheticTexture::Wood, c2, c, 0.05f);
    const float ky = i == 0 && doors == 2 ? y0 + w - 0.06f : y0 + 0.06f;
    b.ellipsoid (kCabinet, V3 (lx / 2 + 0.03f, ky, 0.6f * height), V3 (0.018f, 0.018f, 0.018f), SyntheticTexture::Plain,
                 V3 (0.8f, 0.7f, 0.3f));
  }
}

void
addLamp (Builder& b, const V3& at, float height)
{
  b.frame (at, 0.f);
  const V3 metal (0.15f, 0.15f, 0.16f);
  b.cylinder (kLamp, 0.f, 0.f, 0.f, 0.03f, 0.16f, SyntheticTexture::Plain, metal);
  b.cylinder (kLamp, 0.f, 0.f, 0.03f, height - 0.25f, 0.014f, SyntheticTexture::Plain, metal);
  b.cylinder (kLamp, 0.f, 0.f, height - 0.32f, height, 0.21f, SyntheticTexture::Emissive, V3 (1.f, 0.86f, 0.55f));
}

void
addPlant (Builder& b, const V3& at)
{
  b.frame (at, 0.f);
  Pcg32& r = b.rng ();
  const V3 pot = b.jitter (V3 (0.62f, 0.3f, 0.18f)), pot2 = V3 (0.45f, 0.2f, 0.12f);
  b.cylinder (kPlant, 0.f, 0.f, 0.f, 0.34f, 0.16f, SyntheticTexture::Noise, pot, pot2, 0.05f);
  b.cylinder (kPlant, 0.f, 0.f, 0.34f, 0.38f, 0.175f, SyntheticTexture::Plain, pot2);
  b.cylinder (kPlant, 0.f, 0.f, 0.36f, 0.75f, 0.018f, SyntheticTexture::Plain, V3 (0.25f, 0.35f, 0.12f));
  const int blobs = 6 + r.below (3);
  for (int i = 0; i < blobs; ++i) {
    const float a = 2.f * kPi * (i + r.uniform (0.f, 0.6f)) / blobs;
    const float rr = r.uniform (0.08f, 0.2f);
    const float z = r.uniform (0.62f, 1.05f);
    const float s = r.uniform (0.1f, 0.16f);
    const V3 g = b.jitter (V3 (0.12f, 0.42f, 0.1f), 0.25f);
    b.ellipsoid (kPlant, V3 (rr * std::cos (a), rr * std::sin (a), z), V3 (s, 0.8f * s, 0.65f * s),
                 SyntheticTexture::Noise, g, 0.5f * g, 0.04f);
  }
}

/** \brief Boxes stacked at a spot (yaw jitter each). */
void
addBoxes (Builder& b, const V3& at, int count)
{
  Pcg32& r = b.rng ();
  float z = 0.f;
  for (int i = 0; i < count; ++i) {
    const float sx = r.uniform (0.18f, 0.26f), sy = r.uniform (0.15f, 0.22f), sz = r.uniform (0.12f, 0.2f);
    b.frame (at + V3 (r.uniform (-0.03f, 0.03f), r.uniform (-0.03f, 0.03f), z), r.uniform (-0.4f, 0.4f));
    const V3 c = b.jitter (V3 (0.62f, 0.45f, 0.26f), 0.12f);
    b.box (kBox, V3 (-sx, -sy, 0.f), V3 (sx, sy, 2.f * sz), SyntheticTexture::Noise, c, 0.8f * c, 0.03f);
    // a tape strip on top
    b.box (kBox, V3 (-sx, -0.03f, 2.f * sz), V3 (sx, 0.03f, 2.f * sz + 0.003f), SyntheticTexture::Plain,
           V3 (0.75f, 0.65f, 0.45f));
    z += 2.f * sz + 0.003f;
  }
}

void
addBall (Builder& b, const V3& at, float radius)
{
  b.frame (at, b.rng ().uniform (0.f, 2.f * kPi));
  const Eigen::Matrix3f tilt = Eigen::AngleAxisf (0.5f, V3::UnitX ()).toRotationMatrix ();
  b.add (SyntheticShape::Ellipsoid, kBall, V3 (0.f, 0.f, radius), V3::Constant (radius), SyntheticTexture::Checker,
         V3 (0.85f, 0.1f, 0.08f), V3 (0.92f, 0.9f, 0.85f), 0.1f, tilt);
}

/** \brief Builds the room shell and the furniture of a layout. */
void
buildLayout (SyntheticScene& scene, const SyntheticSceneConfig& cfg, Pcg32& rng)
{
  std::vector<SyntheticPrimitive>& prims = scene.primitives;
  Builder b (prims, rng);
  const float lx = 5.f + rng.uniform (-0.15f, 0.15f), ly = 4.f + rng.uniform (-0.15f, 0.15f), lz = 2.6f;
  scene.room_min = V3::Zero ();
  scene.room_max = V3 (lx, ly, lz);
  const float t = 0.1f, m = 0.12f;
  const bool office = cfg.layout == "office";

  // shell: floor, ceiling, four walls (thick boxes outside the room), baseboards
  const V3 wall_c = office ? b.jitter (V3 (0.72f, 0.74f, 0.76f), 0.04f) : b.jitter (V3 (0.80f, 0.74f, 0.62f), 0.04f);
  const V3 accent = office ? V3 (0.35f, 0.48f, 0.55f) : V3 (0.62f, 0.38f, 0.30f);
  if (office)
    b.box (kFloor, V3 (-m, -m, -t), V3 (lx + m, ly + m, 0.f), SyntheticTexture::Checker, V3 (0.55f, 0.55f, 0.52f),
           V3 (0.36f, 0.37f, 0.38f), 0.5f);
  else
    b.box (kFloor, V3 (-m, -m, -t), V3 (lx + m, ly + m, 0.f), SyntheticTexture::Planks, V3 (0.58f, 0.4f, 0.22f),
           V3 (0.42f, 0.26f, 0.13f), 0.16f);
  b.box (kCeiling, V3 (-m, -m, lz), V3 (lx + m, ly + m, lz + t), SyntheticTexture::Plain, V3 (0.9f, 0.9f, 0.88f));
  b.box (kWall, V3 (-t, -m, -t), V3 (0.f, ly + m, lz + t), SyntheticTexture::Noise, wall_c, 0.9f * wall_c, 0.4f);
  b.box (kWall, V3 (lx, -m, -t), V3 (lx + t, ly + m, lz + t), SyntheticTexture::Noise, accent, 0.88f * accent, 0.4f);
  b.box (kWall, V3 (-m, -t, -t), V3 (lx + m, 0.f, lz + t), SyntheticTexture::Noise, wall_c, 0.9f * wall_c, 0.4f);
  b.box (kWall, V3 (-m, ly, -t), V3 (lx + m, ly + t, lz + t), SyntheticTexture::Noise, wall_c, 0.9f * wall_c, 0.4f);
  const V3 base (0.93f, 0.92f, 0.9f);
  const float bb = 0.015f, bh = 0.09f;
  b.box (kWall, V3 (0.f, 0.f, 0.f), V3 (bb, ly, bh), SyntheticTexture::Plain, base);
  b.box (kWall, V3 (lx - bb, 0.f, 0.f), V3 (lx, ly, bh), SyntheticTexture::Plain, base);
  b.box (kWall, V3 (0.f, 0.f, 0.f), V3 (lx, bb, bh), SyntheticTexture::Plain, base);
  b.box (kWall, V3 (0.f, ly - bb, 0.f), V3 (lx, ly, bh), SyntheticTexture::Plain, base);

  const auto j = [&rng] (float a) { return rng.uniform (-a, a); };
  const V3 chair_colors[4] = {V3 (0.7f, 0.15f, 0.1f), V3 (0.15f, 0.5f, 0.25f), V3 (0.85f, 0.6f, 0.12f),
                              V3 (0.25f, 0.3f, 0.6f)};

  if (!office) {
    // living room: rug and dining table in the middle, four chairs, sofa on the +y wall,
    // sideboard on the -x wall, door on the -y wall, picture above the sofa, plant and
    // lamp in corners, boxes and a ball on the floor
    b.frame (V3::Zero (), 0.f);
    const V3 rc (0.5f * lx + j (0.1f), 0.5f * ly + j (0.1f), 0.f);
    b.box (kRug, rc + V3 (-1.25f, -0.9f, 0.f), rc + V3 (1.25f, 0.9f, 0.012f), SyntheticTexture::Checker,
           V3 (0.55f, 0.12f, 0.12f), V3 (0.85f, 0.78f, 0.62f), 0.25f);
    const V3 tc = rc + V3 (j (0.1f), j (0.1f), 0.f);
    const float tyaw = j (0.12f);
    addTable (b, tc, tyaw, 1.3f, 0.8f, 0.76f);
    const int chairs = 2 + rng.below (3); // 2..4
    const V3 offs[4] = {V3 (-0.95f, 0.f, 0.f), V3 (0.95f, 0.f, 0.f), V3 (0.f, -0.62f, 0.f), V3 (0.f, 0.62f, 0.f)};
    const float yaws[4] = {0.f, kPi, 0.5f * kPi, -0.5f * kPi};
    for (int i = 0; i < chairs; ++i) {
      const V3 at = tc + rotZ (tyaw) * offs[i] + V3 (j (0.06f), j (0.06f), 0.f);
      addChair (b, at, yaws[i] + tyaw + j (0.25f), b.jitter (chair_colors[i], 0.1f));
    }
    addSofa (b, V3 (0.5f * lx + 0.4f + j (0.15f), ly - 0.47f, 0.f), -0.5f * kPi, 2.1f);
    addCabinet (b, V3 (0.24f, 0.45f * ly + j (0.2f), 0.f), 0.f, 0.46f, 1.2f, 0.85f);
    addPlant (b, V3 (0.32f + j (0.04f), ly - 0.32f + j (0.04f), 0.f));
    addLamp (b, V3 (lx - 0.3f, ly - 0.3f, 0.f), 1.65f);
    addBoxes (b, V3 (lx - 0.45f + j (0.05f), 0.45f + j (0.05f), 0.f), 2 + rng.below (2));
    addBall (b, V3 (lx - 1.1f + j (0.2f), 0.75f + j (0.15f), 0.f), 0.13f);
    // picture above the sofa (local +y faces into the room: -y world)
    b.frame (V3 (0.5f * lx + 0.4f + j (0.2f), ly - 0.02f, 1.55f), kPi);
    b.box (kPicture, V3 (-0.45f, -0.02f, -0.3f), V3 (0.45f, 0.02f, 0.3f), SyntheticTexture::Painting, V3::Zero (),
           V3 (0.1f, 0.07f, 0.05f));
    // door on the -y wall (local +y faces into the room: +y world)
    b.frame (V3 (1.1f + j (0.15f), 0.f, 0.f), 0.f);
    b.box (kDoor, V3 (-0.5f, -0.01f, 0.f), V3 (0.5f, 0.025f, 2.1f), SyntheticTexture::Plain, V3 (0.95f, 0.95f, 0.93f));
    b.box (kDoor, V3 (-0.45f, 0.f, 0.f), V3 (0.45f, 0.04f, 2.04f), SyntheticTexture::Wood, V3 (0.5f, 0.3f, 0.16f),
           V3 (0.36f, 0.2f, 0.1f), 0.05f);
    b.ellipsoid (kDoor, V3 (0.36f, 0.07f, 1.f), V3 (0.03f, 0.03f, 0.03f), SyntheticTexture::Plain,
                 V3 (0.8f, 0.7f, 0.3f));
  }
  else {
    // office: desk against the +x wall, two chairs, tall bookcase on the +y wall, small sofa
    // on the -x wall, door on the +y wall, picture on the -y wall, boxes by the door,
    // plant and lamp in the -y corners, ball under the desk
    b.frame (V3::Zero (), 0.f);
    const V3 rc (0.45f * lx + j (0.1f), 0.45f * ly + j (0.1f), 0.f);
    b.box (kRug, rc + V3 (-1.f, -0.8f, 0.f), rc + V3 (1.f, 0.8f, 0.012f), SyntheticTexture::Fabric,
           V3 (0.2f, 0.35f, 0.3f), V3 (0.1f, 0.2f, 0.18f), 0.03f);
    const V3 dc (lx - 0.42f, 0.5f * ly + j (0.3f), 0.f);
    addTable (b, dc, 0.5f * kPi, 1.6f, 0.75f, 0.74f);
    const int chairs = 2 + rng.below (2);
    addChair (b, dc + V3 (-0.75f, -0.35f + j (0.05f), 0.f), j (0.3f), b.jitter (chair_colors[3], 0.1f));
    addChair (b, dc + V3 (-0.75f, 0.45f + j (0.05f), 0.f), j (0.3f), b.jitter (chair_colors[0], 0.1f));
    if (chairs > 2)
      addChair (b, rc + V3 (0.55f, -0.1f, 0.f), kPi + j (0.4f), b.jitter (chair_colors[2], 0.1f));
    addTable (b, rc + V3 (-0.25f, 0.1f, 0.f), j (0.2f), 0.9f, 0.6f, 0.45f); // coffee table
    addCabinet (b, V3 (0.45f * lx + j (0.2f), ly - 0.2f, 0.f), -0.5f * kPi, 0.38f, 1.4f, 1.9f);
    addSofa (b, V3 (0.47f, 0.45f * ly + j (0.2f), 0.f), 0.f, 1.7f);
    addPlant (b, V3 (lx - 0.3f, 0.3f, 0.f));
    addLamp (b, V3 (0.3f, 0.3f, 0.f), 1.7f);
    addBoxes (b, V3 (lx - 0.5f, ly - 0.45f, 0.f), 2 + rng.below (2));
    addBall (b, V3 (1.6f + j (0.2f), 0.6f + j (0.1f), 0.f), 0.11f);
    b.frame (V3 (0.5f * lx + j (0.3f), 0.02f, 1.5f), 0.f);
    b.box (kPicture, V3 (-0.55f, -0.02f, -0.35f), V3 (0.55f, 0.02f, 0.35f), SyntheticTexture::Painting, V3::Zero (),
           V3 (0.85f, 0.85f, 0.82f));
    b.frame (V3 (lx - 1.0f + j (0.1f), ly, 0.f), kPi);
    b.box (kDoor, V3 (-0.5f, -0.01f, 0.f), V3 (0.5f, 0.025f, 2.1f), SyntheticTexture::Plain, V3 (0.3f, 0.3f, 0.32f));
    b.box (kDoor, V3 (-0.45f, 0.f, 0.f), V3 (0.45f, 0.04f, 2.04f), SyntheticTexture::Plain, V3 (0.78f, 0.8f, 0.82f));
    b.ellipsoid (kDoor, V3 (0.36f, 0.07f, 1.f), V3 (0.03f, 0.03f, 0.03f), SyntheticTexture::Plain,
                 V3 (0.6f, 0.6f, 0.62f));
  }
  for (SyntheticPrimitive& p : prims)
    computeBounds (p);
}

// ---------------------------------------------------------------------------------------
// Camera path
// ---------------------------------------------------------------------------------------
Pose
lookPose (const V3& position, float yaw, float pitch)
{
  const V3 f (std::cos (pitch) * std::cos (yaw), std::cos (pitch) * std::sin (yaw), std::sin (pitch));
  const V3 right = f.cross (V3::UnitZ ()).normalized ();
  const V3 down = f.cross (right);
  Pose T = Pose::Identity ();
  T.block<3, 1> (0, 0) = right;
  T.block<3, 1> (0, 1) = down;
  T.block<3, 1> (0, 2) = f;
  T.block<3, 1> (0, 3) = position;
  return T;
}

std::vector<Pose>
cameraPath (const SyntheticScene& scene, int views, Pcg32& rng)
{
  const V3 size = scene.room_max - scene.room_min;
  const V3 c = scene.room_min + 0.5f * size;
  const float rx = 0.33f * size.x (), ry = 0.3f * size.y ();
  const float phase = rng.uniform (0.f, 2.f * kPi), p1 = rng.uniform (0.f, 2.f * kPi),
              p2 = rng.uniform (0.f, 2.f * kPi), p3 = rng.uniform (0.f, 2.f * kPi);
  std::vector<Pose> poses;
  poses.reserve (views);
  for (int i = 0; i < views; ++i) {
    const float t = 2.f * kPi * static_cast<float> (i) / static_cast<float> (views);
    const float a = t + phase;
    const V3 pos (c.x () + rx * std::cos (a), c.y () + ry * std::sin (a), 1.45f + 0.12f * std::sin (2.f * t + p1));
    const float yaw = std::atan2 (c.y () - pos.y (), c.x () - pos.x ()) + 0.38f * std::sin (3.f * t + p2);
    const float pitch = -0.17f + 0.11f * std::sin (2.f * t + p3);
    poses.push_back (lookPose (pos, yaw, pitch));
  }
  return poses;
}

// ---------------------------------------------------------------------------------------
// Surfaces: sampling and tessellation
// ---------------------------------------------------------------------------------------

/** \brief One piece of a primitive's surface: a box face, a cylinder side or cap, an
  * ellipsoid. */
struct Surface
{
  int prim;
  int part; // box: 2 * axis + (positive ? 1 : 0); cylinder: 0 side, 1 top, 2 bottom; ellipsoid: 0
  float area;
};

float
ellipsoidArea (const V3& h)
{
  // Knud Thomsen's approximation (relative error < 1.1 %)
  const float pw = 1.6075f;
  const float ap = std::pow (h.x (), pw), bp = std::pow (h.y (), pw), cp = std::pow (h.z (), pw);
  return 4.f * kPi * std::pow ((ap * bp + ap * cp + bp * cp) / 3.f, 1.f / pw);
}

std::vector<Surface>
surfaces (const SyntheticScene& scene)
{
  std::vector<Surface> out;
  for (int i = 0; i < static_cast<int> (scene.primitives.size ()); ++i) {
    const SyntheticPrimitive& p = scene.primitives[i];
    const V3& h = p.half;
    switch (p.shape) {
      case SyntheticShape::Box:
        for (int axis = 0; axis < 3; ++axis) {
          const float area = 4.f * h[(axis + 1) % 3] * h[(axis + 2) % 3];
          out.push_back ({i, 2 * axis, area});
          out.push_back ({i, 2 * axis + 1, area});
        }
        break;
      case SyntheticShape::Cylinder:
        out.push_back ({i, 0, 2.f * kPi * h.x () * 2.f * h.z ()});
        out.push_back ({i, 1, kPi * h.x () * h.x ()});
        out.push_back ({i, 2, kPi * h.x () * h.x ()});
        break;
      case SyntheticShape::Ellipsoid:
        out.push_back ({i, 0, ellipsoidArea (h)});
        break;
    }
  }
  return out;
}

/** \brief Uniformly samples a local point and local normal on a surface piece. */
void
sampleSurface (const SyntheticPrimitive& p, int part, Pcg32& rng, V3& q, V3& n)
{
  const V3& h = p.half;
  switch (p.shape) {
    case SyntheticShape::Box: {
      const int axis = part / 2, a = (axis + 1) % 3, b = (axis + 2) % 3;
      const float s = (part & 1) ? 1.f : -1.f;
      q[axis] = s * h[axis];
      q[a] = rng.uniform (-h[a], h[a]);
      q[b] = rng.uniform (-h[b], h[b]);
      n = V3::Zero ();
      n[axis] = s;
      return;
    }
    case SyntheticShape::Cylinder: {
      if (part == 0) {
        const float phi = rng.uniform (0.f, 2.f * kPi);
        n = V3 (std::cos (phi), std::sin (phi), 0.f);
        q = V3 (h.x () * n.x (), h.x () * n.y (), rng.uniform (-h.z (), h.z ()));
      }
      else {
        const float phi = rng.uniform (0.f, 2.f * kPi), r = h.x () * std::sqrt (rng.uniform ());
        const float s = part == 1 ? 1.f : -1.f;
        q = V3 (r * std::cos (phi), r * std::sin (phi), s * h.z ());
        n = V3 (0.f, 0.f, s);
      }
      return;
    }
    case SyntheticShape::Ellipsoid: {
      // uniform direction, then rejection on the area element of the map u -> h .* u
      const float min_h = h.minCoeff ();
      for (int tries = 0; tries < 64; ++tries) {
        const float z = rng.uniform (-1.f, 1.f), phi = rng.uniform (0.f, 2.f * kPi);
        const float rr = std::sqrt (std::max (0.f, 1.f - z * z));
        const V3 u (rr * std::cos (phi), rr * std::sin (phi), z);
        const float w = u.cwiseQuotient (h).norm () * min_h; // in (0, 1]
        q = u.cwiseProduct (h);
        n = u.cwiseQuotient (h).normalized ();
        if (rng.uniform () < w)
          return;
      }
      return;
    }
  }
}

constexpr float kVisibilityOffset = 0.003f;

void
sampleCloud (SyntheticScene& scene, int count, Pcg32& rng)
{
  const std::vector<Surface> surf = surfaces (scene);
  std::vector<double> cdf (surf.size ());
  double total = 0.0;
  for (std::size_t i = 0; i < surf.size (); ++i) {
    total += surf[i].area;
    cdf[i] = total;
  }
  const std::vector<Light> lights = sceneLights (scene);
  const ShadowCaster caster = makeShadowCaster (scene.primitives, lights);
  PlyMesh& c = scene.cloud;
  c = PlyMesh ();
  c.positions.reserve (count);
  c.normals.reserve (count);
  c.colors.reserve (count);
  c.labels.reserve (count);
  const std::size_t max_tries = static_cast<std::size_t> (count) * 100 + 1000;
  std::size_t tries = 0;
  while (static_cast<int> (c.positions.size ()) < count) {
    if (++tries > max_tries)
      throw InputError (kSource, "could not sample enough visible surface points");
    const double r = static_cast<double> (rng.next ()) / 4294967296.0 * total;
    const std::size_t k = std::min (
        surf.size () - 1, static_cast<std::size_t> (std::upper_bound (cdf.begin (), cdf.end (), r) - cdf.begin ()));
    const SyntheticPrimitive& p = scene.primitives[surf[k].prim];
    V3 q = V3::Zero (), nl = V3::Zero ();
    sampleSurface (p, surf[k].part, rng, q, nl);
    const V3 x = p.center + p.R * q;
    const V3 n = (p.R * nl).normalized ();
    if (hiddenPoint (scene, x + kVisibilityOffset * n, static_cast<std::size_t> (surf[k].prim)))
      continue;
    c.positions.push_back (x);
    c.normals.push_back (n);
    c.colors.push_back (shade (p, x, q, nl, n, lights, &caster));
    c.labels.push_back (p.label);
  }
}

/** \brief Appends a grid surface of primitive `self`: vertex (i, j) = f(i / nu, j / nv), i in
  * [0, nu] (the last column is the first one when wrap_u), j in [0, nv]; the degenerate
  * triangles of a row collapsed to a point (collapse_v0: j = 0, collapse_v1: j = nv) are
  * skipped, and triangles whose centroid is hidden are dropped. */
template <typename F>
void
appendGrid (const SyntheticScene& scene, std::size_t self, int nu, int nv, F f, bool wrap_u, bool collapse_v0,
            bool collapse_v1, std::vector<V3>& pos, std::vector<V3>& nrm, std::vector<V3>& q_local,
            std::vector<V3>& n_local, std::vector<std::array<std::int32_t, 3>>& tri)
{
  const SyntheticPrimitive& p = scene.primitives[self];
  const auto base = static_cast<std::int32_t> (pos.size ());
  const int cols = wrap_u ? nu : nu + 1;
  for (int j = 0; j <= nv; ++j)
    for (int i = 0; i < cols; ++i) {
      V3 q, n;
      f (static_cast<float> (i) / nu, static_cast<float> (j) / nv, q, n);
      q_local.push_back (q);
      n_local.push_back (n);
      pos.push_back (p.center + p.R * q);
      nrm.push_back ((p.R * n).normalized ());
    }
  const auto id = [&] (int i, int j) { return base + j * cols + (wrap_u ? i % nu : i); };
  const auto keep = [&] (std::int32_t a, std::int32_t b, std::int32_t c) {
    const V3 centroid = (pos[a] + pos[b] + pos[c]) / 3.f;
    const V3 n = (nrm[a] + nrm[b] + nrm[c]).normalized ();
    if (!hiddenPoint (scene, centroid + kVisibilityOffset * n, self))
      tri.push_back ({a, b, c});
  };
  for (int j = 0; j < nv; ++j)
    for (int i = 0; i < nu; ++i) {
      const std::int32_t a = id (i, j), b = id (i + 1, j), c = id (i + 1, j + 1), d = id (i, j + 1);
      if (!(collapse_v0 && j == 0))
        keep (a, b, c);
      if (!(collapse_v1 && j == nv - 1))
        keep (a, c, d);
    }
}

void
tessellate (SyntheticScene& scene, float res)
{
  std::vector<V3> pos, nrm, ql, nl;
  std::vector<int> owner;
  std::vector<std::array<std::int32_t, 3>> tri;
  const auto steps = [res] (float length, int min_steps) {
    return std::max (min_steps, static_cast<int> (std::ceil (length / res)));
  };
  for (std::size_t pi = 0; pi < scene.primitives.size (); ++pi) {
    const SyntheticPrimitive& p = scene.primitives[pi];
    const V3& h = p.half;
    switch (p.shape) {
      case SyntheticShape::Box:
        for (int axis = 0; axis < 3; ++axis)
          for (int sgn = -1; sgn <= 1; sgn += 2) {
            // tangents with a x b = normal, so triangles wind counter-clockwise seen from outside
            int a = (axis + 1) % 3, b = (axis + 2) % 3;
            if (sgn < 0)
              std::swap (a, b);
            appendGrid (
                scene, pi, steps (2.f * h[a], 1), steps (2.f * h[b], 1),
                [&] (float u, float v, V3& q, V3& n) {
                  q[axis] = sgn * h[axis];
                  q[a] = (2.f * u - 1.f) * h[a];
                  q[b] = (2.f * v - 1.f) * h[b];
                  n = V3::Zero ();
                  n[axis] = static_cast<float> (sgn);
                },
                false, false, false, pos, nrm, ql, nl, tri);
          }
        break;
      case SyntheticShape::Cylinder: {
        const int na = steps (2.f * kPi * h.x (), 12);
        appendGrid (
            scene, pi, na, steps (2.f * h.z (), 1),
            [&] (float u, float v, V3& q, V3& n) {
              const float phi = 2.f * kPi * u;
              n = V3 (std::cos (phi), std::sin (phi), 0.f);
              q = V3 (h.x () * n.x (), h.x () * n.y (), (2.f * v - 1.f) * h.z ());
            },
            true, false, false, pos, nrm, ql, nl, tri);
        for (int sgn = -1; sgn <= 1; sgn += 2)
          appendGrid (
              scene, pi, na, steps (h.x (), 1),
              [&] (float u, float v, V3& q, V3& n) {
                // v = 0 at the centre, v = 1 on the rim; orientation flips with the cap
                const float phi = 2.f * kPi * (sgn > 0 ? 1.f - u : u);
                q = V3 (v * h.x () * std::cos (phi), v * h.x () * std::sin (phi), sgn * h.z ());
                n = V3 (0.f, 0.f, static_cast<float> (sgn));
              },
              true, true, false, pos, nrm, ql, nl, tri);
        break;
      }
      case SyntheticShape::Ellipsoid: {
        const int na = steps (2.f * kPi * std::max (h.x (), h.y ()), 12), nz = steps (kPi * h.z (), 6);
        appendGrid (
            scene, pi, na, nz,
            [&] (float u, float v, V3& q, V3& n) {
              const float phi = 2.f * kPi * u, theta = kPi * (1.f - v); // v = 0: south pole
              const V3 d (std::sin (theta) * std::cos (phi), std::sin (theta) * std::sin (phi), std::cos (theta));
              q = d.cwiseProduct (h);
              n = d.cwiseQuotient (h).normalized ();
            },
            true, true, true, pos, nrm, ql, nl, tri);
        break;
      }
    }
    owner.resize (pos.size (), static_cast<int> (pi));
  }

  // keep only the vertices that some kept triangle uses
  std::vector<std::int32_t> remap (pos.size (), -1);
  PlyMesh& m = scene.mesh;
  m = PlyMesh ();
  const std::vector<Light> lights = sceneLights (scene);
  const ShadowCaster caster = makeShadowCaster (scene.primitives, lights);
  for (auto& t : tri)
    for (int k = 0; k < 3; ++k) {
      std::int32_t& r = remap[t[k]];
      if (r < 0) {
        r = static_cast<std::int32_t> (m.positions.size ());
        const SyntheticPrimitive& p = scene.primitives[owner[t[k]]];
        m.positions.push_back (pos[t[k]]);
        m.normals.push_back (nrm[t[k]]);
        m.colors.push_back (shade (p, pos[t[k]], ql[t[k]], nl[t[k]], nrm[t[k]], lights, &caster));
        m.labels.push_back (p.label);
      }
      t[k] = r;
    }
  m.triangles = std::move (tri);
}

// ---------------------------------------------------------------------------------------
// Imperfect geometry
// ---------------------------------------------------------------------------------------
/** \brief Standard normal (Box-Muller on two uniforms of the stream). */
float
gaussian (Pcg32& rng)
{
  const float u1 = (static_cast<float> (rng.next () >> 8) + 0.5f) * (1.f / 16777216.f);
  const float u2 = rng.uniform ();
  return std::sqrt (-2.f * std::log (u1)) * std::cos (2.f * kPi * u2);
}

/** \brief Depth noise σ(z) = sigma1 · z² (per pixel, independent) and holes: the hit pixels
  * where a value-noise field (cells of 6 px, a fresh seed per view) is highest, exactly
  * round(holes · hits) of them, so holes come as blobs. */
void
degradeDepth (DepthImage& d, float sigma1, float holes, Pcg32& rng)
{
  const std::uint32_t seed = rng.next ();
  for (float& z : d.data)
    if (z > 0.f && sigma1 > 0.f)
      z = std::max (1e-3f, z + sigma1 * z * z * gaussian (rng));
  if (!(holes > 0.f))
    return;
  std::vector<std::pair<float, std::size_t>> v;
  v.reserve (d.data.size ());
  for (int y = 0; y < d.height; ++y)
    for (int x = 0; x < d.width; ++x) {
      const std::size_t p = std::size_t (y) * std::size_t (d.width) + std::size_t (x);
      if (d.data[p] > 0.f)
        v.emplace_back (valueNoise (Eigen::Vector3f (x / 6.f, y / 6.f, 0.5f), seed), p);
    }
  const std::size_t k =
      std::min (v.size (), static_cast<std::size_t> (std::lround (double (holes) * double (v.size ()))));
  if (k == 0)
    return;
  std::nth_element (v.begin (), v.begin () + std::ptrdiff_t (k - 1), v.end (), [] (const auto& a, const auto& b) {
    return a.first > b.first || (a.first == b.first && a.second < b.second);
  });
  for (std::size_t j = 0; j < k; ++j)
    d.data[v[j].second] = 0.f;
}

/** \brief The pose as a tracker would report it: position + N(0, t²) per axis, rotation
  * R · Exp(ω) with ω ~ N(0, r²) per axis (radians, camera frame). */
Pose
jitterPose (const Pose& T, float t, float r, Pcg32& rng)
{
  Eigen::Vector3f w, dt;
  for (int a = 0; a < 3; ++a)
    w[a] = r * gaussian (rng);
  for (int a = 0; a < 3; ++a)
    dt[a] = t * gaussian (rng);
  Pose out = T;
  const float angle = w.norm ();
  if (angle > 0.f)
    out.block<3, 3> (0, 0) = T.block<3, 3> (0, 0) * Eigen::AngleAxisf (angle, w / angle).toRotationMatrix ();
  out.block<3, 1> (0, 3) += dt;
  return out;
}

} // namespace

std::vector<std::string>
syntheticClassNames ()
{
  return {"wall", "floor", "ceiling", "table", "chair", "cabinet", "sofa",
          "lamp", "plant", "picture", "door",  "box",   "ball",    "rug"};
}

void
renderSyntheticView (const SyntheticScene& scene, const PinholeCamera& camera, const Pose& c2w, ImageRGB8* rgb,
                     DepthImage* depth, LabelImage* labels)
{
  const int w = camera.width, h = camera.height;
  if (rgb)
    *rgb = ImageRGB8 (w, h, 0);
  if (depth)
    *depth = DepthImage (w, h, 0.f);
  if (labels)
    *labels = LabelImage (w, h, -1);
  const Eigen::Matrix3f R = c2w.block<3, 3> (0, 0);
  const V3 o = c2w.block<3, 1> (0, 3);
  const std::vector<Light> lights = sceneLights (scene);
  const ShadowCaster caster = makeShadowCaster (scene.primitives, lights);
  const std::vector<SyntheticPrimitive>& prims = scene.primitives;
  const int np = static_cast<int> (prims.size ());
  // per-primitive ray origin in local coordinates (the same for every pixel)
  std::vector<V3> o_local (np);
  std::vector<Eigen::Matrix3f> Rt (np);
  for (int i = 0; i < np; ++i) {
    Rt[i] = prims[i].R.transpose ();
    o_local[i] = Rt[i] * (o - prims[i].center);
  }
  // Tile culling: each primitive's box is projected (its 8 corners) to a pixel rectangle;
  // a tile only tests the primitives whose rectangle (plus a pixel) overlaps it. Primitives
  // reaching behind the camera are tested everywhere. Conservative and in index order, so the
  // result is the same as testing every primitive.
  constexpr int kTile = 16;
  const int tiles_x = (w + kTile - 1) / kTile, tiles_y = (h + kTile - 1) / kTile;
  std::vector<std::vector<int>> tile_prims (static_cast<std::size_t> (tiles_x) * tiles_y);
  const Eigen::Matrix3f Rcw = R.transpose ();
  for (int i = 0; i < np; ++i) {
    const SyntheticPrimitive& p = prims[i];
    float u0 = std::numeric_limits<float>::infinity (), v0 = u0, u1 = -u0, v1 = -u0;
    bool everywhere = false;
    for (int corner = 0; corner < 8 && !everywhere; ++corner) {
      const V3 s ((corner & 1) ? 1.f : -1.f, (corner & 2) ? 1.f : -1.f, (corner & 4) ? 1.f : -1.f);
      const V3 pc = Rcw * (p.center + p.R * s.cwiseProduct (p.half * 1.001f) - o);
      if (pc.z () < 1e-3f) {
        everywhere = true;
        break;
      }
      const float u = camera.fx * pc.x () / pc.z () + camera.cx, v = camera.fy * pc.y () / pc.z () + camera.cy;
      u0 = std::min (u0, u);
      u1 = std::max (u1, u);
      v0 = std::min (v0, v);
      v1 = std::max (v1, v);
    }
    for (int ty = 0; ty < tiles_y; ++ty)
      for (int tx = 0; tx < tiles_x; ++tx) {
        const float x0 = static_cast<float> (tx * kTile) - 1.f, x1 = static_cast<float> (tx * kTile + kTile - 1) + 1.f;
        const float y0 = static_cast<float> (ty * kTile) - 1.f, y1 = static_cast<float> (ty * kTile + kTile - 1) + 1.f;
        if (everywhere || (u1 >= x0 && u0 <= x1 && v1 >= y0 && v0 <= y1))
          tile_prims[static_cast<std::size_t> (ty) * tiles_x + tx].push_back (i);
      }
  }
#pragma omp parallel for schedule(dynamic, 4) if (std::size_t(w) * std::size_t(h) > 4096)
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const V3 d = R * camera.direction (static_cast<float> (x), static_cast<float> (y));
      const V3 inv_d = d.cwiseInverse ();
      float best = std::numeric_limits<float>::infinity ();
      int hit = -1;
      V3 n_hit = V3::Zero ();
      for (const int i : tile_prims[static_cast<std::size_t> (y / kTile) * tiles_x + x / kTile]) {
        const SyntheticPrimitive& p = prims[i];
        if (!rayHitsAabb (o, inv_d, p.aabb_min, p.aabb_max, best))
          continue;
        float t;
        V3 n;
        if (intersectLocal (p, o_local[i], Rt[i] * d, 1e-4f, t, n) && t < best) {
          best = t;
          hit = i;
          n_hit = n;
        }
      }
      if (hit < 0)
        continue;
      // the direction has unit z in camera coordinates, so t is the depth along the axis
      if (depth)
        depth->at (x, y) = best;
      if (labels)
        labels->at (x, y) = prims[hit].label;
      if (rgb) {
        const SyntheticPrimitive& p = prims[hit];
        const V3 q = o_local[hit] + best * (Rt[hit] * d);
        const V3 xw = o + best * d;
        const auto c = shade (p, xw, q, n_hit, (p.R * n_hit).normalized (), lights, &caster);
        for (int k = 0; k < 3; ++k)
          rgb->at (x, y, k) = c[k];
      }
    }
  }
}

SyntheticScene
generateSyntheticScene (const SyntheticSceneConfig& config)
{
  require (config.width >= 8 && config.height >= 8 && config.width <= 8192 && config.height <= 8192, kSource,
           "image size must be between 8 and 8192 pixels, got " + std::to_string (config.width) + "x" +
               std::to_string (config.height));
  require (config.views >= 1 && config.views <= 100000, kSource, "views must be in 1..100000");
  require (config.points >= 0 && config.points <= 100000000, kSource, "points must be in 0..1e8");
  require (config.layout == "living_room" || config.layout == "office", kSource,
           "unknown layout '" + config.layout + "' (expected living_room or office)");
  require (config.mesh_resolution >= 0.005f && config.mesh_resolution <= 1.f, kSource,
           "mesh_resolution must be in [0.005, 1] m");
  require (!config.name.empty () && config.name.find ('/') == std::string::npos, kSource,
           "the scene name must be a non-empty file name");
  require (config.depth_noise >= 0.f && config.depth_noise <= 1.f, kSource,
           "depth_noise must be in [0, 1] m (std at 1 m)");
  require (config.depth_holes >= 0.f && config.depth_holes < 1.f, kSource, "depth_holes must be in [0, 1)");
  require (config.pose_jitter_translation >= 0.f && config.pose_jitter_translation <= 1.f, kSource,
           "pose_jitter_translation must be in [0, 1] m");
  require (config.pose_jitter_rotation >= 0.f && config.pose_jitter_rotation <= 30.f, kSource,
           "pose_jitter_rotation must be in [0, 30] degrees");

  SyntheticScene scene;
  scene.name = config.name;
  scene.layout = config.layout;
  scene.class_names = syntheticClassNames ();
  // independent streams, so e.g. the point count does not change the camera path
  Pcg32 layout_rng (config.seed, 1), path_rng (config.seed, 2), cloud_rng (config.seed, 3);
  buildLayout (scene, config, layout_rng);

  PinholeCamera& cam = scene.camera;
  cam.width = config.width;
  cam.height = config.height;
  cam.fx = cam.fy = 0.8f * static_cast<float> (config.width);
  cam.cx = 0.5f * static_cast<float> (config.width - 1);
  cam.cy = 0.5f * static_cast<float> (config.height - 1);
  scene.poses = cameraPath (scene, config.views, path_rng);

  const std::size_t n = scene.poses.size ();
  scene.rgb.resize (n);
  scene.depth.resize (n);
  scene.labels.resize (n);
  for (std::size_t i = 0; i < n; ++i)
    renderSyntheticView (scene, cam, scene.poses[i], &scene.rgb[i], &scene.depth[i], &scene.labels[i]);
  scene.true_poses = scene.poses;
  // imperfect geometry, each from its own stream (so a clean scene is unchanged)
  if (config.depth_noise > 0.f || config.depth_holes > 0.f) {
    Pcg32 depth_rng (config.seed, 4);
    for (std::size_t i = 0; i < n; ++i)
      degradeDepth (scene.depth[i], config.depth_noise, config.depth_holes, depth_rng);
  }
  if (config.pose_jitter_translation > 0.f || config.pose_jitter_rotation > 0.f) {
    Pcg32 pose_rng (config.seed, 5);
    for (Pose& T : scene.poses)
      T = jitterPose (T, config.pose_jitter_translation, config.pose_jitter_rotation * kPi / 180.f, pose_rng);
  }

  sampleCloud (scene, config.points, cloud_rng);
  tessellate (scene, config.mesh_resolution);
  return scene;
}

} // namespace simulation
} // namespace spnerf
} // namespace pcl
