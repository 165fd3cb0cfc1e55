/* The few engine calls of pair floc and its fixes that differ between the two particle
 * engines it is compiled for:
 *   - LAMMPS (the PyPI wheel, 2025; default), loaded as a plugin (plugin.cpp);
 *   - LIGGGHTS 3.8 (-DFLOC_LIGGGHTS), whose API is that of LAMMPS in about 2013, registered
 *     into a running instance by liggghts/floc_liggghts.cpp.
 * The physics (floc_forces.h) and every line of the pair style and fixes are shared; only
 * what is spelled differently by the two APIs goes through this header: formatted errors,
 * number parsing, fix lookup and creation, the neighbor-list request, variable-size forward
 * communication, fix virial set-up, atom callbacks and the restart signatures. */
#ifndef FLOC_ENGINE_H
#define FLOC_ENGINE_H

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "fix.h"
#include "force.h"
#include "modify.h"
#include "neighbor.h"

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <string>
#include <vector>

#ifdef FLOC_LIGGGHTS
#include "neigh_request.h"
#else
#include "utils.h"
#endif

namespace FlocEngine {

using LAMMPS_NS::bigint;

#ifdef FLOC_LIGGGHTS
/* ---- LIGGGHTS 3.8 ----------------------------------------------------------------- */

// fmt-like "{}" / "{:.Nf}" substitution, enough for the messages of pair floc
inline void format_into(std::ostringstream &out, const char *f)
{
  out << f;
}

template <typename T, typename... Rest>
void format_into(std::ostringstream &out, const char *f, const T &value, const Rest &...rest)
{
  const char *open = std::strchr(f, '{');
  const char *close = open ? std::strchr(open, '}') : nullptr;
  if (!open || !close) {
    out << f;
    return;
  }
  out.write(f, open - f);
  std::ostringstream one;
  const std::string spec(open + 1, close);
  if (spec.size() > 3 && spec.compare(0, 2, ":.") == 0 && spec.back() == 'f') {
    one.setf(std::ios::fixed);
    one.precision(std::stoi(spec.substr(2, spec.size() - 3)));
  }
  one << value;
  out << one.str();
  format_into(out, close + 1, rest...);
}

template <typename... Args>
std::string format(const std::string &f, const Args &...args)
{
  std::ostringstream out;
  format_into(out, f.c_str(), args...);
  return out.str();
}

template <typename... Args>
[[noreturn]] void all(LAMMPS_NS::Error *error, const char *file, int line, const std::string &f,
                      const Args &...args)
{
  error->all(file, line, format(f, args...).c_str());
  std::exit(1);    // not reached: LIGGGHTS' Error::all ends the process itself
}

template <typename... Args>
void warning(LAMMPS_NS::Error *error, const char *file, int line, const std::string &f,
             const Args &...args)
{
  error->warning(file, line, format(f, args...).c_str());
}

inline double numeric(LAMMPS_NS::LAMMPS *lmp, const char *file, int line, const char *s)
{
  return lmp->force->numeric(file, line, s);
}

inline bigint bnumeric(LAMMPS_NS::LAMMPS *lmp, const char *file, int line, const char *s)
{
  return static_cast<bigint>(lmp->force->inumeric(file, line, s));
}

inline bool logical(LAMMPS_NS::LAMMPS *lmp, const char *file, int line, const char *s)
{
  const std::string v = s;
  if (v == "yes" || v == "on" || v == "true" || v == "1") return true;
  if (v == "no" || v == "off" || v == "false" || v == "0") return false;
  all(lmp->error, file, line, "expected yes or no, not '{}'", v);
}

inline void bounds(LAMMPS_NS::LAMMPS *lmp, const char *, int, char *s, int nmax, int &lo, int &hi)
{
  lmp->force->bounds(s, nmax, lo, hi);
}

inline void sfread(LAMMPS_NS::LAMMPS *lmp, const char *file, int line, void *p, size_t size,
                   size_t n, FILE *fp)
{
  if (std::fread(p, size, n, fp) != n) lmp->error->one(file, line, "truncated restart file");
}

inline bool is_respa(const char *style)
{
  return std::strncmp(style, "respa", 5) == 0;
}

inline LAMMPS_NS::Fix *fix_by_id(LAMMPS_NS::Modify *modify, const char *id)
{
  const int i = modify->find_fix(id);
  return i >= 0 ? modify->fix[i] : nullptr;
}

inline LAMMPS_NS::Fix *add_fix(LAMMPS_NS::Modify *modify, const std::string &line)
{
  std::istringstream in(line);
  std::vector<std::string> words;
  for (std::string w; in >> w;) words.push_back(w);
  std::vector<char *> argv;
  for (auto &w : words) argv.push_back(&w[0]);
  modify->add_fix(static_cast<int>(argv.size()), argv.data());
  return fix_by_id(modify, words[0].c_str());
}

// a half list in which pairs across ranks are stored on both (newton off)
inline void request_half_newton_off(LAMMPS_NS::Neighbor *neighbor, LAMMPS_NS::Pair *pair)
{
  const int irq = neighbor->request(pair);
  neighbor->requests[irq]->newton = 2;
}

// forward communication of `width` values per atom (pack returns the total count)
inline void forward_comm(LAMMPS_NS::Comm *comm, LAMMPS_NS::Fix *fix, int)
{
  comm->forward_comm_variable_fix(fix);
}

constexpr int ATOM_GROW = 0, ATOM_RESTART = 1;

// an atom tag stored in a double: exact for LIGGGHTS' 32-bit tags
inline double tag_as_double(LAMMPS_NS::tagint t)
{
  return static_cast<double>(t);
}

inline LAMMPS_NS::tagint double_as_tag(double d)
{
  return static_cast<LAMMPS_NS::tagint>(d);
}

#else
/* ---- LAMMPS (2025) ---------------------------------------------------------------- */

template <typename... Args>
[[noreturn]] void all(LAMMPS_NS::Error *error, const char *file, int line, const std::string &f,
                      Args &&...args)
{
  error->all(file, line, f, std::forward<Args>(args)...);
}

template <typename... Args>
void warning(LAMMPS_NS::Error *error, const char *file, int line, const std::string &f,
             Args &&...args)
{
  error->warning(file, line, f, std::forward<Args>(args)...);
}

inline double numeric(LAMMPS_NS::LAMMPS *lmp, const char *file, int line, const char *s)
{
  return LAMMPS_NS::utils::numeric(file, line, s, false, lmp);
}

inline bigint bnumeric(LAMMPS_NS::LAMMPS *lmp, const char *file, int line, const char *s)
{
  return LAMMPS_NS::utils::bnumeric(file, line, s, false, lmp);
}

inline bool logical(LAMMPS_NS::LAMMPS *lmp, const char *file, int line, const char *s)
{
  return LAMMPS_NS::utils::logical(file, line, s, false, lmp) != 0;
}

inline void bounds(LAMMPS_NS::LAMMPS *lmp, const char *file, int line, char *s, int nmax,
                   int &lo, int &hi)
{
  LAMMPS_NS::utils::bounds(file, line, s, 1, nmax, lo, hi, lmp->error);
}

inline void sfread(LAMMPS_NS::LAMMPS *lmp, const char *file, int line, void *p, size_t size,
                   size_t n, FILE *fp)
{
  LAMMPS_NS::utils::sfread(file, line, p, size, n, fp, nullptr, lmp->error);
}

inline bool is_respa(const char *style)
{
  return LAMMPS_NS::utils::strmatch(style, "^respa");
}

inline LAMMPS_NS::Fix *fix_by_id(LAMMPS_NS::Modify *modify, const char *id)
{
  return modify->get_fix_by_id(id);
}

inline LAMMPS_NS::Fix *add_fix(LAMMPS_NS::Modify *modify, const std::string &line)
{
  return modify->add_fix(line);
}

inline void request_half_newton_off(LAMMPS_NS::Neighbor *neighbor, LAMMPS_NS::Pair *pair)
{
  neighbor->add_request(pair, LAMMPS_NS::NeighConst::REQ_NEWTON_OFF);
}

inline void forward_comm(LAMMPS_NS::Comm *comm, LAMMPS_NS::Fix *fix, int width)
{
  comm->forward_comm(fix, width);
}

constexpr int ATOM_GROW = LAMMPS_NS::Atom::GROW, ATOM_RESTART = LAMMPS_NS::Atom::RESTART;

inline double tag_as_double(LAMMPS_NS::tagint t)
{
  return LAMMPS_NS::ubuf(t).d;
}

inline LAMMPS_NS::tagint double_as_tag(double d)
{
  return static_cast<LAMMPS_NS::tagint>(LAMMPS_NS::ubuf(d).i);
}
#endif

}    // namespace FlocEngine

/* Member-function spellings that differ: the forward-communication pair of a fix, the restart
   readers of a pair (LIGGGHTS passes the file's version), the pair's energy/virial set-up,
   and a fix's virial set-up. */
#ifdef FLOC_LIGGGHTS
#define FLOC_PACK_FORWARD_COMM pack_comm
#define FLOC_UNPACK_FORWARD_COMM unpack_comm
#define FLOC_RESTART_VERSION , const int, const int
#define FLOC_RESTART_VERSION_ARGS , 0, 0
#define FLOC_PAIR_EV_INIT(eflag, vflag) \
  do {                                    \
    if ((eflag) || (vflag)) ev_setup(eflag, vflag); \
    else evflag = vflag_fdotr = 0;        \
  } while (0)
#define FLOC_PAIR_COPYMODE 0
#define FLOC_FIX_VIRIAL_FLAGS() (virial_flag = 1)
#define FLOC_FIX_V_INIT(vflag) \
  do {                           \
    if (vflag) v_setup(vflag);   \
    else evflag = 0;             \
  } while (0)
#define FLOC_FIX_VFLAG_EITHER evflag
#else
#define FLOC_PACK_FORWARD_COMM pack_forward_comm
#define FLOC_UNPACK_FORWARD_COMM unpack_forward_comm
#define FLOC_RESTART_VERSION
#define FLOC_RESTART_VERSION_ARGS
#define FLOC_PAIR_EV_INIT(eflag, vflag) ev_init(eflag, vflag)
#define FLOC_PAIR_COPYMODE copymode
#define FLOC_FIX_VIRIAL_FLAGS() (virial_global_flag = virial_peratom_flag = 1, thermo_virial = 1)
#define FLOC_FIX_V_INIT(vflag) v_init(vflag)
#define FLOC_FIX_VFLAG_EITHER vflag_either
#endif

#define FLOC_ERROR(...) FlocEngine::all(error, FLERR, __VA_ARGS__)
#define FLOC_WARNING(...) FlocEngine::warning(error, FLERR, __VA_ARGS__)

#endif
