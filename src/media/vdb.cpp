// vdb.cpp - the OpenVDB bridge of "grid" media (see media/vdb.h): the only file that
// includes OpenVDB. Reads a float grid into the dense lattice of media/grid.h (voxel
// centres as lattice vertices over the active bounding box grown by one voxel) and
// writes a lattice back as a sparse float grid. OpenVDB's exceptions stop here: every
// failure becomes a status and a reason.
#include "media/vdb.h"

#include <cmath>
#include <cstdio>
#include <exception>
#include <mutex>
#include <vector>

#include <openvdb/openvdb.h>

extern "C" {
#include "media/grid.h"
}

namespace {

std::once_flag vdb_init;

ptpb_status reason(char *why, size_t n, ptpb_status st, const char *msg)
{
    std::snprintf(why, n, "%s", msg);
    return st;
}

// 1 if the transform maps index axes onto world axes with positive scales.
bool axis_aligned(const openvdb::math::Transform &xf, double scale[3])
{
    if (!xf.isLinear())
        return false;
    openvdb::Vec3d o = xf.indexToWorld(openvdb::Vec3d(0, 0, 0));
    for (int k = 0; k < 3; k++) {
        openvdb::Vec3d e(0, 0, 0);
        e[k] = 1;
        openvdb::Vec3d a = xf.indexToWorld(e) - o;
        for (int j = 0; j < 3; j++)
            if (j != k && std::fabs(a[j]) > 1e-9 * std::fabs(a[k]))
                return false;
        if (!(a[k] > 0))
            return false;
        scale[k] = a[k];
    }
    return true;
}

} // namespace

extern "C" ptpb_status medium_grid_load_vdb(const char *path, const char *name, struct medium_grid **out, char *why,
                                            size_t why_size)
{
    *out = nullptr;
    try {
        std::call_once(vdb_init, [] { openvdb::initialize(); });
        openvdb::io::File file(path);
        file.open();
        if (!file.hasGrid(name)) {
            std::string names;
            for (auto it = file.beginName(); it != file.endName(); ++it)
                names += (names.empty() ? "" : ", ") + *it;
            file.close();
            std::snprintf(why, why_size, "no grid named \"%s\" (the file has: %s)", name,
                          names.empty() ? "none" : names.c_str());
            return PTPB_ERR_SCENE;
        }
        openvdb::GridBase::Ptr base = file.readGrid(name);
        file.close();
        openvdb::FloatGrid::Ptr grid = openvdb::gridPtrCast<openvdb::FloatGrid>(base);
        if (!grid)
            return reason(why, why_size, PTPB_ERR_SCENE, "the grid is not a float grid (expected a density)");
        double scale[3];
        if (!axis_aligned(grid->transform(), scale))
            return reason(why, why_size, PTPB_ERR_SCENE,
                          "the grid's transform is not a scale and translation (rotated or non-linear grids are "
                          "not supported)");
        if (grid->background() != 0.0f)
            return reason(why, why_size, PTPB_ERR_SCENE, "the grid's background is not 0");
        openvdb::CoordBBox bb = grid->evalActiveVoxelBoundingBox();
        if (bb.empty())
            return reason(why, why_size, PTPB_ERR_SCENE, "the grid has no active voxels");
        bb.expand(1);
        openvdb::Coord dim = bb.dim();
        double count = (double)dim.x() * dim.y() * dim.z();
        if (dim.x() > 16384 || dim.y() > 16384 || dim.z() > 16384 || count > (double)(1 << 28))
            return reason(why, why_size, PTPB_ERR_SCENE, "the grid's active box is too large for a dense lattice");
        std::vector<float> v((size_t)count);
        openvdb::FloatGrid::ConstAccessor acc = grid->getConstAccessor();
        size_t i = 0;
        for (int z = bb.min().z(); z <= bb.max().z(); z++)
            for (int y = bb.min().y(); y <= bb.max().y(); y++)
                for (int x = bb.min().x(); x <= bb.max().x(); x++)
                    v[i++] = acc.getValue(openvdb::Coord(x, y, z));
        openvdb::Vec3d lo = grid->transform().indexToWorld(bb.min()), hi = grid->transform().indexToWorld(bb.max());
        bbox box = {v3(lo.x(), lo.y(), lo.z()), v3(hi.x(), hi.y(), hi.z())};
        return medium_grid_create(dim.x(), dim.y(), dim.z(), box, v.data(), out, why, why_size);
    } catch (const std::exception &e) {
        std::snprintf(why, why_size, "cannot read the .vdb file: %s", e.what());
        return PTPB_ERR_SCENE;
    }
}

extern "C" ptpb_status medium_grid_write_vdb(const char *path, const char *name, const struct medium_grid *g,
                                             char *why, size_t why_size)
{
    try {
        std::call_once(vdb_init, [] { openvdb::initialize(); });
        openvdb::FloatGrid::Ptr grid = openvdb::FloatGrid::create(0.0f);
        grid->setName(name);
        grid->setGridClass(openvdb::GRID_FOG_VOLUME);
        const int n[3] = {g->nx, g->ny, g->nz};
        const double lo[3] = {g->box.lo.x, g->box.lo.y, g->box.lo.z}, hi[3] = {g->box.hi.x, g->box.hi.y, g->box.hi.z};
        openvdb::Vec3d s;
        for (int k = 0; k < 3; k++)
            s[k] = n[k] > 1 ? (hi[k] - lo[k]) / (n[k] - 1) : hi[k] - lo[k];
        openvdb::math::Transform::Ptr xf = openvdb::math::Transform::createLinearTransform(1.0);
        xf->preScale(s);
        xf->postTranslate(openvdb::Vec3d(lo[0], lo[1], lo[2]));
        grid->setTransform(xf);
        openvdb::FloatGrid::Accessor acc = grid->getAccessor();
        for (int z = 0; z < g->nz; z++)
            for (int y = 0; y < g->ny; y++)
                for (int x = 0; x < g->nx; x++) {
                    float v = g->v[x + (size_t)g->nx * (y + (size_t)g->ny * z)];
                    if (v != 0.0f)
                        acc.setValue(openvdb::Coord(x, y, z), v);
                }
        openvdb::io::File file(path);
        openvdb::GridPtrVec grids{grid};
        file.write(grids);
        file.close();
        return PTPB_OK;
    } catch (const std::exception &e) {
        std::snprintf(why, why_size, "cannot write \"%s\": %s", path, e.what());
        return PTPB_ERR_IO;
    }
}
