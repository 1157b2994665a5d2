// Output files of a segmentation run: labels, PLYs, pictures, report.json and report.md.
#include "pipeline_internal.h"

#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/viz/render.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

namespace fs = std::filesystem;

namespace pcl
{
namespace spnerf
{
namespace pipeline
{
namespace
{
std::string
path (const OutputContext& ctx, const std::string& name)
{
  return ctx.folder.path (name);
}
} // namespace

void
writeOutputs (const OutputContext& ctx, RunReport& report, std::ostream& log)
{
  const std::size_t n = ctx.cloud.size ();
  {
    std::ostringstream os;
    for (int l : ctx.labels)
      os << l << "\n";
    writeTextFileAtomic (path (ctx, RunFolder::kLabels), os.str ());
  }
  {
    std::ostringstream os;
    for (const auto& name : ctx.class_names)
      os << name << "\n";
    writeTextFileAtomic (path (ctx, RunFolder::kClasses), os.str ());
  }
  io::PlyMesh labeled;
  labeled.positions = ctx.cloud.positions;
  labeled.normals = ctx.cloud.normals;
  labeled.labels.assign (ctx.labels.begin (), ctx.labels.end ());
  labeled.colors.resize (n);
  for (std::size_t i = 0; i < n; ++i)
    labeled.colors[i] = ctx.labels[i] < 0 ? std::array<std::uint8_t, 3>{{0, 0, 0}} : viz::classColor (ctx.labels[i]);
  labeled.triangles = ctx.cloud.triangles;
  io::writePly (path (ctx, RunFolder::kLabeledPly), labeled);

  io::PlyMesh sp;
  sp.positions = ctx.cloud.positions;
  sp.normals = ctx.cloud.normals;
  sp.labels.assign (ctx.superpoints.begin (), ctx.superpoints.end ());
  sp.colors.resize (n);
  for (std::size_t i = 0; i < n; ++i)
    sp.colors[i] =
        ctx.superpoints[i] < 0 ? std::array<std::uint8_t, 3>{{0, 0, 0}} : viz::superpointColor (ctx.superpoints[i]);
  sp.triangles = ctx.cloud.triangles;
  io::writePly (path (ctx, RunFolder::kSuperpointsPly), sp);

  report.outputs = {RunFolder::kLabels, RunFolder::kLabeledPly, RunFolder::kSuperpointsPly, RunFolder::kClasses,
                    RunFolder::kText,   RunFolder::kReportJson, RunFolder::kReportMd};
  if (ctx.field)
    report.outputs.push_back (RunFolder::kField);
  if (isRegularFile (path (ctx, RunFolder::kEmbeddings)))
    report.outputs.push_back (RunFolder::kEmbeddings);

  if (!ctx.spec.run.no_renders)
    report.renders = writeRenders (ctx, log);
}

} // namespace pipeline
} // namespace spnerf
} // namespace pcl

namespace pcl
{
namespace spnerf
{
namespace pipeline
{
void
writeReports (const RunFolder& folder, const RunReport& report)
{
  writeTextFileAtomic (folder.path (RunFolder::kReportJson), report.toJson ().dump (2) + "\n");
  writeTextFileAtomic (folder.path (RunFolder::kReportMd), report.toMarkdown ());
}

} // namespace pipeline
} // namespace spnerf
} // namespace pcl
