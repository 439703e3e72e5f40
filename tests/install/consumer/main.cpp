// A user's program: includes the installed umbrella header and links proprio::proprio only.
#include <proprio/proprio.hpp>

#include <cstdio>

int main() {
  const auto status = proprio::Status::ok;
  std::printf("consumer: %s\n", status == proprio::Status::ok ? "ok" : "broken");
  return status == proprio::Status::ok ? 0 : 1;
}
