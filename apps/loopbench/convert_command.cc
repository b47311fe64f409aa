// loopbench convert: between g2o, TORO and iSAM text.

#include "commands.h"
#include "common.h"

namespace loopbench::cli {

int RunConvert(const ConvertCommandOptions& o) {
  FileFormat to;
  if (!ParseFileFormat(o.to, &to)) throw UsageError("unknown output format '" + o.to + "'");
  ReadSummary read;
  const Problem2D problem = ReadInput(o.in, o.from, {o.strict, o.quiet}, &read);
  WriteProblemFile(problem, o.out, to);
  return 0;
}

}  // namespace loopbench::cli
