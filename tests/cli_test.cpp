// The cbrtf command line: each bad input is one error line naming the file, a non-zero
// exit and no output; the happy path prints the KB summary in the paper's form.
#include <fstream>
#include <regex>

#include <gtest/gtest.h>

#include "test_support.h"
#include "volume/volume_io.h"

namespace fs = std::filesystem;
using namespace cbr::test;


TEST(Cli, PhantomThenKbBuildAndInfo) {
    ScratchDir tmp;
    const RunResult ph = runCbrtf("phantom --count 3 --seed 4 --quiet --out " + (tmp / "pop").string());
    ASSERT_EQ(ph.exitCode, 0) << ph.err;
    const RunResult build = runCbrtf("kb build --quiet --out " + (tmp / "kb.sqlite").string() + " " + (tmp / "pop").string());
    ASSERT_EQ(build.exitCode, 0) << build.err;
    const RunResult info = runCbrtf("kb info --kb " + (tmp / "kb.sqlite").string());
    ASSERT_EQ(info.exitCode, 0) << info.err;
    EXPECT_NE(info.out.find("volumes 3, rays 576"), std::string::npos) << info.out;
    EXPECT_TRUE(std::regex_search(info.out, std::regex(
        "SOI occurrences over rays: artery \\d+, bone \\d+, kidney \\d+, liver \\d+, lung \\d+, spleen \\d+")))
        << info.out;
    const RunResult list = runCbrtf("kb info --volumes --kb " + (tmp / "kb.sqlite").string());
    EXPECT_NE(list.out.find("phantom_002  "), std::string::npos) << list.out;
    const RunResult json = runCbrtf("kb info --json --kb " + (tmp / "kb.sqlite").string());
    EXPECT_NE(json.out.find("\"soi_occurrences\""), std::string::npos);

    // Refusals: existing outputs, unless --force.
    expectOneErrorLine(runCbrtf("phantom --count 1 --quiet --out " + (tmp / "pop").string()), "--force");
    expectOneErrorLine(runCbrtf("kb build --quiet --out " + (tmp / "kb.sqlite").string() + " " + (tmp / "pop").string()),
                       "kb.sqlite");
    EXPECT_EQ(runCbrtf("kb build --quiet --force --out " + (tmp / "kb.sqlite").string() + " " + (tmp / "pop").string()).exitCode, 0);
}

TEST(Cli, BadInputsGiveOneLineAndNoOutput) {
    ScratchDir tmp;
    const std::string kb = (tmp / "kb.sqlite").string();
    expectOneErrorLine(runCbrtf("kb build --out " + kb + " " + (tmp / "nothing").string()), "nothing");
    EXPECT_FALSE(fs::exists(kb));
    EXPECT_FALSE(fs::exists(kb + ".partial"));

    fs::create_directories(tmp / "empty");
    expectOneErrorLine(runCbrtf("kb build --out " + kb + " " + (tmp / "empty").string()), "no volumes found");
    EXPECT_FALSE(fs::exists(kb));

    std::ofstream(tmp / "labels.json") << "{ not json";
    expectOneErrorLine(runCbrtf("kb build --out " + kb + " " + (tmp / "labels.json").string()), "labels.json");
    EXPECT_FALSE(fs::exists(kb));

    std::ofstream(tmp / "fake.sqlite") << "hello, I am not a database, but I am long enough to have a header";
    expectOneErrorLine(runCbrtf("kb info --kb " + (tmp / "fake.sqlite").string()), "fake.sqlite");
    expectOneErrorLine(runCbrtf("kb info --kb " + (tmp / "missing.sqlite").string()), "missing.sqlite");
    expectOneErrorLine(runCbrtf("kb build --soi liver,liver --out " + kb + " " + (tmp / "empty").string()), "--soi");
    for (const char* n : {"0", "-3", "4097", "1e9", "many"}) {
        expectOneErrorLine(runCbrtf("kb build --rays-per-axis " + std::string(n) + " --out " + kb + " " + (tmp / "empty").string()),
                           "--rays-per-axis");
        EXPECT_FALSE(fs::exists(kb)) << n;
    }
}

TEST(Cli, CorruptVolumeInADatasetFailsWithoutPartialKb) {
    ScratchDir tmp;
    ASSERT_EQ(runCbrtf("phantom --count 2 --seed 3 --quiet --out " + (tmp / "pop").string()).exitCode, 0);
    const fs::path victim = tmp / "pop" / "phantom_001_ct.nii.gz";
    fs::resize_file(victim, fs::file_size(victim) / 3);
    const std::string kb = (tmp / "kb.sqlite").string();
    expectOneErrorLine(runCbrtf("kb build --quiet --out " + kb + " " + (tmp / "pop").string()), "phantom_001_ct.nii.gz");
    EXPECT_FALSE(fs::exists(kb)) << "a failed build must not leave a KB";
    EXPECT_FALSE(fs::exists(kb + ".partial"));
}

TEST(Cli, FeaturesAndRetrieveEndToEnd) {
    ScratchDir tmp;
    ASSERT_EQ(runCbrtf("phantom --count 3 --seed 6 --quiet --out " + (tmp / "pop").string()).exitCode, 0);
    const std::string kb = (tmp / "kb.sqlite").string();
    ASSERT_EQ(runCbrtf("kb build --quiet --out " + kb + " " + (tmp / "pop").string()).exitCode, 0);
    const std::string ct = (tmp / "pop" / "phantom_000_ct.nii.gz").string();
    const cbr::Geometry g = cbr::readCtVolume(ct).geom;
    const cbr::Vec3 c = g.indexToPhysical({g.dims[0] / 2.0, g.dims[1] / 2.0, g.dims[2] / 2.0});
    const std::string z = std::to_string(c.z), y = std::to_string(c.y);
    const std::string line = " --volume " + ct + " --from -120," + y + "," + z + " --to 120," + y + "," + z;
    // Image methods need features first.
    expectOneErrorLine(runCbrtf("retrieve --kb " + kb + line), "kb features");
    const RunResult f = runCbrtf("kb features --quiet --builtin --kb " + kb);
    ASSERT_EQ(f.exitCode, 0) << f.err;
    EXPECT_NE(f.out.find("builtin-v1-"), std::string::npos);
    EXPECT_NE(f.out.find("ray-band features of"), std::string::npos) << f.out;
    const RunResult r = runCbrtf("retrieve --json --kb " + kb + line);
    ASSERT_EQ(r.exitCode, 0) << r.err;
    EXPECT_NE(r.out.find("\"method\": \"fused\""), std::string::npos) << "fused is the default";
    EXPECT_NE(r.out.find("\"sample_labels\""), std::string::npos);
    EXPECT_NE(r.out.find("\"phantom_00"), std::string::npos);
    const RunResult d = runCbrtf("retrieve --method dtw --kb " + kb + line);
    ASSERT_EQ(d.exitCode, 0) << d.err;
    EXPECT_NE(d.out.find("SOIs: "), std::string::npos);

    expectOneErrorLine(runCbrtf("retrieve --kb " + kb + " --volume " + ct + " --from 900,900,900 --to 950,950,950"),
                       "misses the volume");
    expectOneErrorLine(runCbrtf("retrieve --kb " + kb + " --volume " + ct + " --from 1,2,3 --to 1,2,3"), "zero length");
    expectOneErrorLine(runCbrtf("retrieve --kb " + kb + " --volume " + ct + " --from 1,2 --to 1,2,3"), "--from");
    expectOneErrorLine(runCbrtf("retrieve --method cosine --kb " + kb + line), "--method");
    expectOneErrorLine(runCbrtf("kb features --quiet --model missing_model.onnx --kb " + kb), "missing_model.onnx");
    std::ofstream(tmp / "bad.onnx") << "definitely not a protobuf";
    expectOneErrorLine(runCbrtf("kb features --quiet --model " + (tmp / "bad.onnx").string() + " --kb " + kb), "bad.onnx");
    expectOneErrorLine(runCbrtf("evaluate --kb " + kb + " --folds 10 --methods ed --out " + (tmp / "ev").string()),
                       "fewer than the 10 folds");
    EXPECT_FALSE(fs::exists(tmp / "ev"));
    const RunResult ev = runCbrtf("evaluate --kb " + kb + " --folds 3 --methods ed,two-stage,fused --out " + (tmp / "ev").string());
    ASSERT_EQ(ev.exitCode, 0) << ev.err;
    EXPECT_NE(ev.out.find("| fused |"), std::string::npos) << ev.out;
    EXPECT_TRUE(fs::exists(tmp / "ev" / "recall.png"));
    EXPECT_TRUE(fs::exists(tmp / "ev" / "evaluation.json"));
    EXPECT_NE(ev.out.find("| two-stage |"), std::string::npos) << ev.out;
}

TEST(Cli, DemoBuildsTheKbAndQueriesAnUnseenPatient) {
    ScratchDir tmp;
    const RunResult r = runCbrtf("demo --count 3 --out " + (tmp / "demo").string());
    ASSERT_EQ(r.exitCode, 0) << r.err;
    EXPECT_TRUE(fs::exists(tmp / "demo" / "kb.sqlite"));
    EXPECT_TRUE(fs::exists(tmp / "demo" / "query.png"));
    std::ifstream in(tmp / "demo" / "README.md");
    const std::string md((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_NE(md.find("- SOIs retrieved, with their confidence"), std::string::npos) << md;
    EXPECT_NE(md.find("- far from the knowledge base: "), std::string::npos) << md;
    EXPECT_NE(md.find("| 1 | phantom_00"), std::string::npos) << md;
    EXPECT_NE(md.find("## The transfer function"), std::string::npos) << md;
    for (const char* f : {"tf_initial.json", "tf_optimised.json", "quarter_initial.png", "quarter_optimised.png"})
        EXPECT_TRUE(fs::exists(tmp / "demo" / f)) << f;
    expectOneErrorLine(runCbrtf("demo --count 3 --out " + (tmp / "demo").string()), "--force");
}

TEST(Cli, EvaluateLinesScoresUserStyleLines) {
    ScratchDir tmp;
    ASSERT_EQ(runCbrtf("phantom --count 3 --seed 6 --quiet --out " + (tmp / "pop").string()).exitCode, 0);
    const std::string kb = (tmp / "kb.sqlite").string();
    ASSERT_EQ(runCbrtf("kb build --quiet --out " + kb + " " + (tmp / "pop").string()).exitCode, 0);
    ASSERT_EQ(runCbrtf("kb features --quiet --builtin --kb " + kb).exitCode, 0);
    ASSERT_EQ(runCbrtf("phantom --count 1 --seed 9 --quiet --out " + (tmp / "unseen").string()).exitCode, 0);
    const RunResult r =
        runCbrtf("evaluate-lines --quiet --lines 6 --kb " + kb + " --out " + (tmp / "lines").string() + " " + (tmp / "unseen").string());
    ASSERT_EQ(r.exitCode, 0) << r.err;
    EXPECT_NE(r.out.find("| phantom_000 | 6 |"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("per-sample agreement"), std::string::npos);
    EXPECT_TRUE(fs::exists(tmp / "lines" / "lines.md"));
    expectOneErrorLine(runCbrtf("evaluate-lines --method cosine --kb " + kb + " --out " + (tmp / "l2").string() + " " +
                                (tmp / "unseen").string()),
                       "--method");
    expectOneErrorLine(runCbrtf("evaluate-lines --kb " + kb + " --out " + (tmp / "l3").string() + " " + (tmp / "nothing").string()),
                       "nothing");
    EXPECT_FALSE(fs::exists(tmp / "l2"));
    EXPECT_FALSE(fs::exists(tmp / "l3"));
}
