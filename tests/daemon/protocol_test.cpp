#include "daemon/server/protocol.h"

#include <gtest/gtest.h>

namespace omninav::protocol {
namespace {

using nlohmann::json;

Request Ok(std::string_view line) {
  auto r = ParseRequest(line);
  if (auto* e = std::get_if<Error>(&r)) {
    ADD_FAILURE() << line << " -> " << e->message;
    return {};
  }
  return std::get<Request>(r);
}

Error Bad(std::string_view line) {
  auto r = ParseRequest(line);
  if (!std::holds_alternative<Error>(r)) {
    ADD_FAILURE() << line << " parsed but should not";
    return {};
  }
  return std::get<Error>(r);
}

TEST(ProtocolTest, ParsesEveryCommand) {
  EXPECT_EQ(Ok(R"({"cmd":"status"})").command, Command::kStatus);
  EXPECT_EQ(Ok(R"({"cmd":"ping","id":"a"})").id, json("a"));
  auto m = Ok(R"({"cmd":"map_start","from":4})");
  EXPECT_EQ(m.command, Command::kMapStart);
  EXPECT_EQ(m.node.id, 4);
  EXPECT_FALSE(Ok(R"({"cmd":"map_start"})").node.valid());
  EXPECT_EQ(Ok(R"({"cmd":"node_add","name":"kitchen"})").name, "kitchen");
  EXPECT_EQ(Ok(R"({"cmd":"map_stop"})").command, Command::kMapStop);
  EXPECT_EQ(Ok(R"({"cmd":"localize"})").command, Command::kLocalize);
  auto g = Ok(R"({"id":9,"cmd":"goto","node":"kitchen"})");
  EXPECT_EQ(g.command, Command::kGoto);
  EXPECT_EQ(g.node.name, "kitchen");
  EXPECT_EQ(g.node.id, -1);
  EXPECT_EQ(g.id, json(9));
  auto d = Ok(R"({"cmd":"drive","v_mps":0.2,"w_radps":-0.5,"duration_s":3})");
  EXPECT_DOUBLE_EQ(d.v_mps, 0.2);
  EXPECT_DOUBLE_EQ(d.w_radps, -0.5);
  EXPECT_DOUBLE_EQ(d.duration_s, 3.0);
  EXPECT_EQ(Ok(R"({"cmd":"stop"})").command, Command::kStop);
  EXPECT_EQ(Ok(R"({"cmd":"nodes"})").command, Command::kNodes);
  EXPECT_EQ(Ok(R"({"cmd":"edges"})").command, Command::kEdges);
  EXPECT_EQ(Ok(R"({"cmd":"node_show","node":0})").node.id, 0);
  EXPECT_EQ(Ok(R"({"cmd":"map_export","format":"png"})").format, Request::Format::kPng);
}

TEST(ProtocolTest, ErrorsHaveStableCodes) {
  EXPECT_EQ(Bad("not json").code, ErrorCode::kBadJson);
  EXPECT_EQ(Bad("").code, ErrorCode::kBadJson);
  EXPECT_EQ(Bad("[1,2]").code, ErrorCode::kBadRequest);
  EXPECT_EQ(Bad(R"({"id":1})").code, ErrorCode::kBadRequest);
  EXPECT_EQ(Bad(R"({"cmd":5})").code, ErrorCode::kBadRequest);
  EXPECT_EQ(Bad(R"({"cmd":"status","id":{"x":1}})").code, ErrorCode::kBadRequest);
  auto u = Bad(R"({"id":3,"cmd":"fly"})");
  EXPECT_EQ(u.code, ErrorCode::kUnknownCommand);
  EXPECT_EQ(u.id, json(3));  // the id is echoed even on errors
  EXPECT_EQ(Bad(R"({"cmd":"status","verbose":true})").code, ErrorCode::kBadArgument);
  EXPECT_EQ(Bad(R"({"cmd":"goto"})").code, ErrorCode::kBadArgument);
  EXPECT_EQ(Bad(R"({"cmd":"goto","node":-2})").code, ErrorCode::kBadArgument);
  EXPECT_EQ(Bad(R"({"cmd":"goto","node":1.5})").code, ErrorCode::kBadArgument);
  EXPECT_EQ(Bad(R"({"cmd":"goto","node":18446744073709551615})").code, ErrorCode::kBadArgument);
  EXPECT_EQ(Bad(R"({"cmd":"goto","node":""})").code, ErrorCode::kBadArgument);
  EXPECT_EQ(Bad(R"({"cmd":"drive","v_mps":0.2,"w_radps":0})").code, ErrorCode::kBadArgument);
  EXPECT_EQ(Bad(R"({"cmd":"drive","v_mps":9,"w_radps":0,"duration_s":1})").code,
            ErrorCode::kBadArgument);
  EXPECT_EQ(Bad(R"({"cmd":"drive","v_mps":"fast","w_radps":0,"duration_s":1})").code,
            ErrorCode::kBadArgument);
  EXPECT_EQ(Bad(R"({"cmd":"drive","v_mps":0.1,"w_radps":0,"duration_s":-1})").code,
            ErrorCode::kBadArgument);
  // Out of double range: the JSON parser itself refuses it.
  EXPECT_EQ(Bad(R"({"cmd":"drive","v_mps":1e999,"w_radps":0,"duration_s":1})").code,
            ErrorCode::kBadJson);
  EXPECT_EQ(Bad(R"({"cmd":"node_add","name":"42"})").code, ErrorCode::kBadArgument);
  EXPECT_EQ(Bad(R"({"cmd":"node_add","name":7})").code, ErrorCode::kBadArgument);
  EXPECT_EQ(Bad(std::string(R"({"cmd":"node_add","name":")") + std::string(100, 'a') + "\"}").code,
            ErrorCode::kBadArgument);
  EXPECT_EQ(Bad(R"({"cmd":"map_export","format":"svg"})").code, ErrorCode::kBadArgument);
  EXPECT_EQ(Bad("{\"cmd\":\"status\xff\"}").code, ErrorCode::kBadJson);  // invalid UTF-8
}

TEST(ProtocolTest, RepliesAreOneJsonLine) {
  const std::string ok = FormatOk(7, {{"state", "READY"}});
  EXPECT_EQ(ok.find('\n'), std::string::npos);
  auto j = json::parse(ok);
  EXPECT_EQ(j["id"], 7);
  EXPECT_EQ(j["ok"], true);
  EXPECT_EQ(j["result"]["state"], "READY");
  const std::string err = FormatError("x", ErrorCode::kNotFound, "no node 3\nreally");
  EXPECT_EQ(err.find('\n'), std::string::npos);  // newlines in messages are escaped
  j = json::parse(err);
  EXPECT_EQ(j["ok"], false);
  EXPECT_EQ(j["error"]["code"], "not_found");
}

TEST(ProtocolTest, FormatRequestRoundTrips) {
  const std::string line = FormatRequest(5, Command::kGoto, {{"node", 3}});
  auto r = Ok(line);
  EXPECT_EQ(r.command, Command::kGoto);
  EXPECT_EQ(r.node.id, 3);
  EXPECT_EQ(r.id, json(5));
}

TEST(ProtocolTest, Base64RoundTrips) {
  for (std::string s : {std::string(""), std::string("a"), std::string("ab"), std::string("abc"),
                        std::string("\x89PNG\r\n\x1a\n\0\xff", 10)}) {
    std::string back;
    ASSERT_TRUE(DecodeBase64(EncodeBase64(s), &back));
    EXPECT_EQ(back, s);
  }
  EXPECT_EQ(EncodeBase64("Man"), "TWFu");
  EXPECT_EQ(EncodeBase64("Ma"), "TWE=");
  std::string out;
  EXPECT_FALSE(DecodeBase64("abc", &out));
  EXPECT_FALSE(DecodeBase64("a*==", &out));
  EXPECT_FALSE(DecodeBase64("ab=c", &out));
}

}  // namespace
}  // namespace omninav::protocol
