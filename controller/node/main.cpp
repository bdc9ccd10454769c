// cdlab-controller: the generic controller node serving every shipped controller kind
// (--controller svd | qpf | loopshaping). All the work is the SDK's; this file only names the
// registry of the shipped kinds.

#include "cdlab/controllers/builtin.hpp"
#include "cdlab/sdk/controller_node.hpp"

int main(int argc, char** argv) {
  return cdlab::sdk::run_controller_node(argc, argv, cdlab::controllers::builtin_controllers(),
                                         "cdlab-controller");
}
