// The test runner: Catch2's session, plus an exit code ctest reports as "Skipped"
// when a test case found none of its real data (../shared/data absent).
#define CATCH_CONFIG_RUNNER
#include <catch2/catch.hpp>

#include "TestData.h"

int main(int argc, char* argv[]) {
    const int failures = Catch::Session().run(argc, argv);
    if (failures == 0 && terracast::test::skippedDataCount() > 0)
        return terracast::test::kSkipExitCode;
    return failures;
}
