/* -*- c++ -*- ----------------------------------------------------------
   demshell: the C plugin record read by LAMMPS' PLUGIN package.
   Declared here because installed LAMMPS trees (the PyPI wheel among them) do not ship
   lammpsplugin.h; the layout is the one documented in the LAMMPS Developer guide
   ("Writing plugins") and unchanged since 2021.
------------------------------------------------------------------------- */

#ifndef DEMSHELL_LAMMPSPLUGIN_API_H
#define DEMSHELL_LAMMPSPLUGIN_API_H

extern "C" {
typedef void *(lammpsplugin_factory1)(void *);
typedef void *(lammpsplugin_factory2)(void *, int, char **);

typedef struct {
  const char *version;
  const char *style;
  const char *name;
  const char *info;
  const char *author;
  union {
    lammpsplugin_factory1 *v1;
    lammpsplugin_factory2 *v2;
  } creator;
  void *handle;
} lammpsplugin_t;

typedef void (*lammpsplugin_regfunc)(lammpsplugin_t *, void *);

__attribute__((visibility("default"))) void lammpsplugin_init(void *, void *, void *);
}

#endif
