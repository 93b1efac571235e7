// echotwin: the command-line tools (DESIGN §5.6).

#include <iostream>

#include "clients/cli/command.hpp"
#include "echotwin_version.hpp"

int main(int argc, char** argv) {
  CLI::App app{"echotwin: command-line tools of the echotwin echo-sounder simulator", "echotwin"};
  app.set_version_flag("--version", std::string("echotwin ") + echotwin::version_line, "Print the version and git revision");
  app.require_subcommand(1);
  for (auto setup : echotwin::cli::command_registry()) setup(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    if (rc != 0) {
      // Usage of the subcommand that was being parsed, or of the whole tool.
      const CLI::App* sub = &app;
      for (const auto* s : app.get_subcommands()) sub = s;
      while (!sub->get_subcommands().empty()) sub = sub->get_subcommands().front();
      std::cerr << sub->help();
    }
    return rc;
  } catch (const echotwin::cli::ExitStatus& s) {
    return s.code;
  } catch (const std::exception& e) {
    std::cerr << "echotwin: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
