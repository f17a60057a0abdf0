#include "clutterpick/model/workspace.h"

#include "output_memo.h"

namespace clutterpick::model {

Workspace::Workspace() = default;
Workspace::~Workspace() = default;
Workspace::Workspace(Workspace&&) noexcept = default;
Workspace& Workspace::operator=(Workspace&&) noexcept = default;

}  // namespace clutterpick::model
