// usvs: moment-based multi-plane ultrasound visual servoing and registration (docs/cli.md).
#include <filesystem>
#include <new>
#include <iostream>

#include "common.hpp"
#include "usvs/core/errors.hpp"

int main(int argc, char** argv) {
  usvs::app::handle_interrupts();
  CLI::App app{"usvs: multi-plane ultrasound visual servoing and registration by image moments"};
  app.set_version_flag("--version", std::string("usvs ") + USVS_VERSION);
  app.require_subcommand(1);
  app.failure_message([](const CLI::App*, const CLI::Error& e) {
    return "usvs: error: " + std::string(e.what()) + " (see --help)\n";
  });
  usvs::app::add_features(app);
  usvs::app::add_servo(app);
  usvs::app::add_phantom(app);
  usvs::app::add_mesh(app);
  usvs::app::add_register(app);
  usvs::app::add_table(app);
  usvs::app::add_study(app);
  usvs::app::add_track(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  } catch (const usvs::core::InputError& e) {
    std::cerr << "usvs: error: " << e.what() << std::endl;
    return 2;
  } catch (const std::filesystem::filesystem_error& e) {
    std::cerr << "usvs: error: " << e.what() << std::endl;
    return 2;
  } catch (const std::invalid_argument& e) {
    std::cerr << "usvs: error: " << e.what() << std::endl;
    return 2;
  } catch (const std::bad_alloc&) {  // a resource limit (ulimit -v, a cgroup), not a bug
    std::cerr << "usvs: error: out of memory (the input needs more memory than usvs may use here)" << std::endl;
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "usvs: internal error: " << e.what() << std::endl;
    return 3;
  }
  return usvs::app::exit_status;
}
